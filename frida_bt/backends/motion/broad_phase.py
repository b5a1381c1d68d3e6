"""The sphere broad phase: which collision pairs may touch, for a batch of configurations.

Built by ``CollisionChecker`` together with its coal model, from the same pair
list, so that the answer is a (N, n_pairs) mask over coal's pairs.  A pair
left False is certainly free (its spheres contain its hulls); a True pair goes
to coal.  All spheres are tested against all primitives of a kind in one numpy
call (cylinders as their bounding boxes: conservative), and against each
other pair by pair.
"""

from __future__ import annotations

import numpy as np

from frida_bt.backends.motion import spheres as sph
from frida_bt.backends.motion.robot_model import RobotModel
from frida_bt.backends.motion.scene import PlanningScene, bounding_half_sizes


class BroadPhase:
    """Sphere indices and primitive tables for one scene and pair list.

    Args:
        spheres: robot and attached-object spheres (owners = geometry indices).
        scene: the scene the pairs come from.
        pairs: coal's collision pairs as (geometry a, geometry b).
        env: (object id or 'octomap', geometry index) of the fixed scene geometries.
    """

    def __init__(self, spheres: sph.SphereSet, scene: PlanningScene, pairs: list[tuple[int, int]],
                 env: list[tuple[str, int]]) -> None:
        self.spheres = spheres
        self.scene = scene
        owner, r = spheres.owner, spheres.radii
        self._primitives(scene, [name for name, _ in env])
        column = {name: c for c, name in enumerate(self.columns)}
        env_name = {gi: name for name, gi in env}
        self_parts: list[tuple[np.ndarray, int]] = []
        env_parts: list[tuple[np.ndarray, int]] = []
        n = len(r)
        for k, (a, b) in enumerate(pairs):
            if a in env_name or b in env_name:
                fixed, moving = (a, b) if a in env_name else (b, a)
                idx = np.flatnonzero(owner == moving)
                env_parts.append((column[env_name[fixed]] * n + idx, k))
            else:
                ia, ib = np.flatnonzero(owner == a), np.flatnonzero(owner == b)
                self_parts.append(((ia[:, None] * n + ib[None, :]).ravel(), k))
        self.self_flat, self.self_pairs, self.self_starts = _grouped(self_parts)
        self.env_flat, self.env_pairs, self.env_starts = _grouped(env_parts)
        self.self_a, self.self_b = np.divmod(self.self_flat, n)
        self.self_r2 = (r[self.self_a] + r[self.self_b]) ** 2
        # With one sphere per geometry every group has one member and reduceat is not needed.
        self.self_single = len(self.self_starts) == len(self.self_flat)
        self.env_single = len(self.env_starts) == len(self.env_flat)
        # Coordinates first: centres are (N, 3, S), so every norm sums three contiguous rows
        # instead of reducing a length-3 last axis (which measured 3x slower in numpy).
        self._homogeneous = np.vstack([spheres.centres.T, np.ones(n)])  # (4, S)
        self._gather = (4 * spheres.joint[None, :] + np.arange(3)[:, None]) * n + np.arange(n)[None, :]
        self._r2 = r**2

    def _primitives(self, scene: PlanningScene, names: list[str]) -> None:
        prims = [n for n in names if n != "octomap"]
        box_names = [n for n in prims if scene.objects[n].shape != "sphere"]
        ball_names = [n for n in prims if scene.objects[n].shape == "sphere"]
        self.columns = box_names + ball_names + (["octomap"] if "octomap" in names else [])
        inv = np.array([np.linalg.inv(scene.objects[n].pose.matrix()) for n in box_names]).reshape(-1, 4, 4)
        # All boxes' frames in one (3B, 3) matrix: one product places every sphere in every box.
        self.box_w = inv[:, :3, :3].reshape(-1, 3)
        self.box_t = inv[:, :3, 3].reshape(-1, 1)
        self.box_half = np.array([bounding_half_sizes(scene.objects[n]) + scene.padding
                                  for n in box_names]).reshape(-1, 1)
        self.ball_c = np.array([scene.objects[n].pose.position for n in ball_names]).reshape(-1, 3)
        self.ball_r = np.array([scene.objects[n].dimensions[0] + scene.padding for n in ball_names])
        self.has_octomap = "octomap" in names

    def suspects(self, robot: RobotModel, qs: np.ndarray, n_pairs: int) -> np.ndarray:
        """Return (N, n_pairs) True where the pair's spheres may touch at that configuration."""
        n = len(qs)
        placements = np.empty((n, 7, 4, 4))
        placements[:, 0] = np.eye(4)
        placements[:, 1:] = robot.fk_batch(qs)
        # Every sphere placed by every joint in one product, then each sphere's own joint taken.
        centres = (placements.reshape(n, 28, 4) @ self._homogeneous).reshape(n, -1)[:, self._gather]
        out = np.zeros((n, n_pairs), dtype=bool)
        if len(self.self_flat):
            diff = centres[:, :, self.self_a] - centres[:, :, self.self_b]
            diff *= diff
            hits = diff.sum(axis=1) < self.self_r2
            out[:, self.self_pairs] = hits if self.self_single else np.logical_or.reduceat(
                hits, self.self_starts, axis=1)
        if len(self.env_flat):
            hits = self._env_hits(centres).reshape(n, -1)[:, self.env_flat]
            out[:, self.env_pairs] = hits if self.env_single else np.logical_or.reduceat(
                hits, self.env_starts, axis=1)
        return out

    def _env_hits(self, centres: np.ndarray) -> np.ndarray:
        """Return (N, n_columns, S) for centres (N, 3, S): sphere s may touch scene column c."""
        cols = []
        n, s = len(centres), centres.shape[2]
        if len(self.box_half):
            local = self.box_w @ centres
            local += self.box_t
            excess = np.abs(local, out=local)
            excess -= self.box_half
            np.maximum(excess, 0.0, out=excess)
            excess *= excess
            cols.append(excess.reshape(n, -1, 3, s).sum(axis=2) < self._r2)
        if len(self.ball_r):
            diff = centres[:, None, :, :] - self.ball_c[None, :, :, None]
            diff *= diff
            cols.append(diff.sum(axis=2) < (self.spheres.radii[None, :] + self.ball_r[:, None]) ** 2)
        if self.has_octomap:
            cols.append(self.scene.octomap.maybe_hits(centres.transpose(0, 2, 1), self.spheres.radii)[:, None, :])
        return cols[0] if len(cols) == 1 else np.concatenate(cols, axis=1)


def attached_spheres(scene: PlanningScene, held: list[tuple[str, int]]) -> list[sph.SphereSet]:
    """Spheres containing each attached primitive, on the wrist (joint 6)."""
    out = []
    for name, gi in held:
        obj = scene.attached[name].obj
        if obj.shape == "sphere":
            c, r = obj.pose.matrix()[:3, 3][None], np.array([obj.dimensions[0] + scene.padding])
        else:
            half = bounding_half_sizes(obj) + scene.padding
            n = int(np.clip(np.ceil(2 * half.max() / 0.04), 1, 6))
            local, r = sph.cover_box(half, n, 0.005)
            m = obj.pose.matrix()
            c = local @ m[:3, :3].T + m[:3, 3]
        out.append(sph.SphereSet(np.full(len(r), scene.attached[name].joint), np.full(len(r), gi), c, r))
    return out


def _grouped(parts: list[tuple[np.ndarray, int]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flatten (indices, pair) groups into (flat indices, pair ids, group starts) for reduceat."""
    parts = [(idx, k) for idx, k in parts if len(idx)]
    if not parts:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    flat = np.concatenate([idx for idx, _ in parts])
    sizes = np.array([len(idx) for idx, _ in parts])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    return flat, np.array([k for _, k in parts]), starts
