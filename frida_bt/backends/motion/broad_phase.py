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
        n, n_cols = len(r), len(self.columns)
        for k, (a, b) in enumerate(pairs):
            if a in env_name or b in env_name:
                fixed, moving = (a, b) if a in env_name else (b, a)
                idx = np.flatnonzero(owner == moving)
                env_parts.append((idx * n_cols + column[env_name[fixed]], k))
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

    def _primitives(self, scene: PlanningScene, names: list[str]) -> None:
        prims = [n for n in names if n != "octomap"]
        box_names = [n for n in prims if scene.objects[n].shape != "sphere"]
        ball_names = [n for n in prims if scene.objects[n].shape == "sphere"]
        self.columns = box_names + ball_names + (["octomap"] if "octomap" in names else [])
        inv = np.array([np.linalg.inv(scene.objects[n].pose.matrix()) for n in box_names]).reshape(-1, 4, 4)
        # All boxes' frames in one (3, 3B) matrix: one product places every sphere in every box.
        self.box_w = inv[:, :3, :3].transpose(2, 0, 1).reshape(3, -1)
        self.box_t = inv[:, :3, 3].reshape(-1)
        self.box_half = np.array([bounding_half_sizes(scene.objects[n]) + scene.padding
                                  for n in box_names]).reshape(-1, 3)
        self.ball_c = np.array([scene.objects[n].pose.position for n in ball_names]).reshape(-1, 3)
        self.ball_r = np.array([scene.objects[n].dimensions[0] + scene.padding for n in ball_names])
        self.has_octomap = "octomap" in names

    def suspects(self, robot: RobotModel, qs: np.ndarray, n_pairs: int) -> np.ndarray:
        """Return (N, n_pairs) True where the pair's spheres may touch at that configuration."""
        placements = np.empty((len(qs), 7, 4, 4))
        placements[:, 0] = np.eye(4)
        placements[:, 1:] = robot.fk_batch(qs)
        centres = sph.world_centres(placements, self.spheres)
        r = self.spheres.radii
        out = np.zeros((len(qs), n_pairs), dtype=bool)
        if len(self.self_flat):
            diff = centres[:, self.self_a] - centres[:, self.self_b]
            hits = np.einsum("npi,npi->np", diff, diff) < self.self_r2
            out[:, self.self_pairs] = hits if self.self_single else np.logical_or.reduceat(
                hits, self.self_starts, axis=1)
        if len(self.env_flat):
            hits = self._env_hits(centres, r).reshape(len(qs), -1)[:, self.env_flat]
            out[:, self.env_pairs] = hits if self.env_single else np.logical_or.reduceat(
                hits, self.env_starts, axis=1)
        return out

    def _env_hits(self, centres: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Return (N, S, n_columns): sphere s may touch scene column c."""
        cols = []
        if len(self.box_half):
            n, k = centres.shape[:2]
            local = (centres @ self.box_w + self.box_t).reshape(n, k, -1, 3)
            excess = np.maximum(np.abs(local) - self.box_half, 0.0)
            cols.append((excess * excess).sum(-1) < (r**2)[None, :, None])
        if len(self.ball_r):
            d = np.linalg.norm(centres[:, :, None, :] - self.ball_c, axis=-1)
            cols.append(d < r[None, :, None] + self.ball_r)
        if self.has_octomap:
            cols.append(self.scene.octomap.maybe_hits(centres, r)[:, :, None])
        return np.concatenate(cols, axis=2)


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
