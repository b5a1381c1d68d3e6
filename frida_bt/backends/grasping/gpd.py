"""GPD-style grasp generator: the :class:`~frida_bt.backends.base.Grasping` backend.

Data flow (one call, no per-call cold start, configs cached):

    cluster --voxelise, normals--> object cloud   scene - table - object --> obstacle points
        --sample (rng)--> Darboux frames --rotations, approach filter--> candidates
        --hand search (placements, depth)--> placed hands --filters--> valid grasps
        --score, suppress near-duplicates--> top-k Grasps, best first, scores kept

Candidates are processed in chunks of samples so that ``time_budget_s`` can
stop the search early (the grasps found so far are ranked and returned).
With the same generator state and a budget that is not hit, the same cluster
gives the same list.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frida_bt.backends.grasping import candidates as cand_mod
from frida_bt.backends.grasping import filters, frames, scoring
from frida_bt.backends.grasping.config import GraspConfig, load_config
from frida_bt.backends.grasping.hand import SIM_HAND, HandGeometry
from frida_bt.backends.child_process import CHILD
from frida_bt.backends.jobs import COMPUTE, ComputeJob
from frida_bt.errors import BackendError
from frida_bt.types import Cluster, Code, FailureKind, Grasp, Pose

SAMPLES_PER_CHUNK = 64
OBJECT_RADIUS = 0.006
"""Scene points within about this of an object point are the object seen again (other
voxelisation, noise), not an obstacle, metres."""
TABLE_BAND = 0.008
"""Scene points this close to the table plane are the table itself; the plane check covers them."""

ReachFn = Callable[[np.ndarray], np.ndarray]
"""Maps (K, 4, 4) grasp-frame poses in link_base to reachability values in [0, 1] (0: unreachable)."""


@dataclass(frozen=True, eq=False)
class GraspSet:
    """Every valid grasp of one search, unranked (arrays of length V), plus counters."""

    rotation: np.ndarray
    position: np.ndarray
    width: np.ndarray
    score: np.ndarray
    terms: dict[str, np.ndarray]
    stats: dict[str, float] = field(default_factory=dict)


class GpdGrasping:
    """Ranked, collision-free, antipodal grasps of a cluster (implements ``Grasping``)."""

    def __init__(self, config_dir: str | Path | None = None, rng: np.random.Generator | None = None,
                 time_budget_s: float = 0.3, hand: HandGeometry = SIM_HAND, reach: ReachFn | None = None) -> None:
        """Create the generator.

        Args:
            config_dir: folder of ``<config>.yaml`` files (default: the package's configs).
            rng: the only source of randomness (sample points); default seed 0.
            time_budget_s: stop sampling new chunks after this many seconds.
            hand: the gripper geometry (default: the measured sim gripper).
            reach: optional IK reachability of grasp poses, folded into the score.
        """
        self._config_dir = Path(config_dir) if config_dir is not None else None
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._budget = float(time_budget_s)
        self._hand = hand
        self._reach = reach
        self._configs: dict[str, GraspConfig] = {}
        self.last_stats: dict[str, float] = {}

    def config(self, name: str) -> GraspConfig:
        """Return the named config, read once."""
        if name not in self._configs:
            self._configs[name] = load_config(name, self._config_dir)
        return self._configs[name]

    def grasps(self, cluster: Cluster, config: str, max_candidates: int) -> ComputeJob[tuple[Grasp, ...]]:
        """Return a job computing up to ``max_candidates`` grasps, best first."""
        return ComputeJob(f"grasps[{config}]", lambda: self.compute(cluster, config, max_candidates))

    def compute(self, cluster: Cluster, config: str, max_candidates: int) -> tuple[Grasp, ...]:
        """Search and rank synchronously.

        Raises:
            BackendError: PERCEPTION/NO_GRASP when no candidate survives the filters.
        """
        cfg = self.config(config)
        found = self.search(cluster, cfg)
        self.last_stats = found.stats
        if len(found.score) == 0:
            raise BackendError(FailureKind.PERCEPTION, Code.NO_GRASP, _no_grasp_message(cluster, cfg, found.stats))
        score = found.score
        if self._reach is not None:
            score = self._with_reach(found, cfg, max_candidates)
        keep = scoring.rank(score, found.position, found.rotation, max_candidates, cfg)
        keep = keep[score[keep] > 0.0]
        if len(keep) == 0:
            raise BackendError(FailureKind.PERCEPTION, Code.NO_GRASP,
                               f"no reachable grasp of '{cluster.label}' with config '{cfg.name}'")
        return tuple(_grasp(found, i, score[i], cfg.name) for i in keep)

    def search(self, cluster: Cluster, cfg: GraspConfig) -> GraspSet:
        """Return every valid grasp of ``cluster`` under ``cfg`` with its score terms (:meth:`search_here`).

        Asked for in the compute worker, the search runs in the compute child
        (``backends.child_process``) on a copy of the generator, whose state comes back
        after it: the search is hundreds of numpy and open3d calls, each of which takes
        the GIL (open3d's normals and numpy's row sorts keep it for milliseconds), and a
        host's tick thread waited behind them.  The child runs the same code on the same
        inputs, so the grasps and the generator's next draws are the same as here.
        """
        if not COMPUTE.running_here():
            return self.search_here(cluster, cfg)
        state = self._rng.bit_generator.state
        found, self._rng.bit_generator.state = CHILD.call(SEARCH_TARGET, cluster, cfg, self._hand, self._budget,
                                                          state)
        return found

    def search_here(self, cluster: Cluster, cfg: GraspConfig) -> GraspSet:
        """Return every valid grasp of ``cluster`` under ``cfg`` with its score terms, in this process.

        Samples come in rounds of ``num_samples``: while fewer than ``min_valid``
        grasps are valid, another round is drawn from the points not sampled yet
        (at most ``sample_rounds``, within the time budget).  Where the hand fits
        only a small part of the surface (a 7 cm ball taken from the front: the
        gripper base meets the table unless the sample is above the ball's centre),
        one round finds a handful of grasps.
        """
        start = time.perf_counter()
        obj = frames.voxelise(cluster.points, cfg.voxel_size)
        if len(obj) < 2 * cfg.min_contacts:
            return _empty({"object_points": float(len(obj))})
        normals = frames.estimate_normals(obj, cfg.normal_radius)
        cloud, cloud_normals, is_object = _collision_cloud(obj, normals, cluster, cfg)
        parts: list = []
        stats = {"object_points": float(len(obj)), "cloud_points": float(len(cloud)), "samples": 0.0,
                 "candidates": 0.0, "placed": 0.0, "samples_used": 0.0, "rounds": 0.0}
        taken = np.zeros(0, dtype=np.int64)
        while stats["rounds"] < cfg.sample_rounds and sum(len(p[0]) for p in parts) < cfg.min_valid:
            if parts and time.perf_counter() - start > self._budget:
                break
            idx = frames.sample_indices(obj, cluster.plane, cfg.num_samples, cfg.sample_above_plane, self._rng,
                                        exclude=taken)
            if len(idx) == 0:
                break
            taken = np.concatenate([taken, idx])
            stats["rounds"] += 1.0
            self._round(idx, obj, normals, (cloud, cloud_normals, is_object), cluster, cfg, start, parts, stats)
        if not parts:
            return _empty({"object_points": float(len(obj))})
        found = _merge(parts, cluster, cfg, self._hand)
        found.stats.update(stats, valid=float(len(found.score)), search_ms=1e3 * (time.perf_counter() - start))
        return found

    def _round(self, idx: np.ndarray, obj: np.ndarray, normals: np.ndarray,
               scene: tuple[np.ndarray, np.ndarray, np.ndarray], cluster: Cluster, cfg: GraspConfig,
               start: float, parts: list, stats: dict[str, float]) -> None:
        """Frame, rotate and check the hands of one round of samples, chunk by chunk, into ``parts``."""
        surf = frames.darboux_frames(obj, normals, idx, cfg.nn_radius)
        cands = cand_mod.hand_rotations(surf, cfg)
        cands = cands.take(cand_mod.approach_filter(cands, surf, cfg))
        stats["samples"] += float(len(idx))
        stats["candidates"] += float(len(cands.sample))
        for lo in range(0, len(idx), SAMPLES_PER_CHUNK):
            if parts and time.perf_counter() - start > self._budget:
                break  # always one chunk: a budget too small for it still yields grasps
            chunk = cands.take((cands.sample >= lo) & (cands.sample < lo + SAMPLES_PER_CHUNK))
            stats["samples_used"] += float(min(SAMPLES_PER_CHUNK, len(idx) - lo))
            parts.append(self._chunk(chunk, surf, *scene, cluster, cfg, stats))

    def _chunk(self, chunk: cand_mod.Candidates, surf: frames.SurfaceFrames, cloud: np.ndarray,
               cloud_normals: np.ndarray, is_object: np.ndarray, cluster: Cluster, cfg: GraspConfig,
               stats: dict[str, float]) -> tuple[np.ndarray, np.ndarray, filters.Checked]:
        origins = surf.points[chunk.sample]
        if len(origins) == 0:
            empty = filters.check(chunk.rotation, origins, np.zeros(0), np.zeros(0), cloud, cloud_normals,
                                  is_object, cluster.plane, self._hand, cfg)
            return chunk.rotation, origins, empty
        local = cand_mod.local_coords(cloud, origins, chunk.rotation)
        valid, centre, depth = cand_mod.search_local(local, chunk.rotation, origins, cluster.plane, self._hand, cfg)
        stats["placed"] += float(valid.sum())
        sel = np.flatnonzero(valid)
        rot, origins, depth = chunk.rotation[sel], origins[sel], depth[sel]
        local_sel = tuple(v[sel] for v in local)
        checked = filters.check(rot, origins, centre[sel], depth, cloud, cloud_normals,
                                is_object, cluster.plane, self._hand, cfg, local=local_sel)
        checked, depth = self._back_off(checked, depth, rot, origins, local_sel, cloud, cloud_normals, is_object,
                                        cluster, cfg)
        ok = checked.valid
        position = origins + rot[:, :, 1] * checked.centre[:, None] + rot[:, :, 2] * depth[:, None]
        return rot[ok], position[ok], _subset(checked, ok)

    def _back_off(self, checked: filters.Checked, depth: np.ndarray, rot: np.ndarray, origins: np.ndarray,
                  local: tuple[np.ndarray, ...], cloud: np.ndarray, cloud_normals: np.ndarray,
                  is_object: np.ndarray, cluster: Cluster, cfg: GraspConfig) -> tuple[filters.Checked, np.ndarray]:
        """Re-check the rejected hands that hold a low body or whose closing tips would hit something.

        First the hands whose closed tips end within ``low_grip_gap`` of the table,
        where they are (raised by the table shortfall, ``Checked.lift``) with the pads
        gripping where they end up closed (``filters._closing``): on a low body the
        open pads see little of its sides (their tips stop well above the table), and
        the tips' sweep meets the sides on which the pads then close.  The
        hands still rejected with a sweep hit (a bottle's shoulder under its neck) are
        re-checked once more, shallower by the measured overlap, so that the tips close
        above the obstacle instead (the hand search pushes as deep as the open hand allows).
        """
        scene = (cloud, cloud_normals, is_object, cluster.plane, self._hand, cfg)
        depth = depth.copy()
        low = np.flatnonzero(~checked.valid & (checked.table_gap <= cfg.low_grip_gap))
        if len(low):
            lowered = depth[low] - checked.lift[low]
            below = filters.check(rot[low], origins[low], checked.centre[low], lowered, *scene,
                                  local=tuple(v[low] for v in local), closed_window=True)
            depth[low[below.valid]] = lowered[below.valid]
            checked = _replace_rows(checked, low[below.valid], _subset(below, below.valid))
        redo = np.flatnonzero(~checked.valid & (checked.retreat > 0.0))
        if len(redo) == 0:
            return checked, depth
        depth[redo] -= checked.retreat[redo]
        again = filters.check(rot[redo], origins[redo], checked.centre[redo], depth[redo], *scene,
                              local=tuple(v[redo] for v in local))
        return _replace_rows(checked, redo, again), depth

    def _with_reach(self, found: GraspSet, cfg: GraspConfig, max_candidates: int) -> np.ndarray:
        """Replace the reach proxy by the reach function on the best few grasps."""
        assert self._reach is not None
        pool = np.argsort(-found.score, kind="stable")[: 4 * max_candidates]
        poses = np.tile(np.eye(4), (len(pool), 1, 1))
        poses[:, :3, :3] = found.rotation[pool]
        poses[:, :3, 3] = found.position[pool]
        terms = {k: v[pool] for k, v in found.terms.items()}
        terms["reach"] = np.clip(np.asarray(self._reach(poses), dtype=np.float64), 0.0, 1.0)
        score = np.zeros_like(found.score)
        score[pool] = scoring.combine(terms, cfg) * (terms["reach"] > 0.0)
        return score


SEARCH_TARGET = f"{__name__}:search_in_child"
"""The compute child's name for :func:`search_in_child` (``CHILD.calls`` counts its searches under it)."""


def search_in_child(cluster: Cluster, cfg: GraspConfig, hand: HandGeometry, budget_s: float,
                    rng_state: dict) -> tuple[GraspSet, dict]:
    """In the compute child: :meth:`GpdGrasping.search_here` with a generator in ``rng_state``; its state after."""
    import open3d  # noqa: F401 - before the search's clock starts: the child's first import would eat its budget

    rng = np.random.Generator(getattr(np.random, rng_state["bit_generator"])())
    rng.bit_generator.state = rng_state
    found = GpdGrasping(rng=rng, time_budget_s=budget_s, hand=hand).search_here(cluster, cfg)
    return found, rng.bit_generator.state


def _collision_cloud(obj: np.ndarray, normals: np.ndarray, cluster: Cluster, cfg: GraspConfig
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return obstacle points (object first), their normals (zero for others) and the object mask."""
    extra = [np.asarray(a, dtype=np.float64).reshape(-1, 3) for a in (cluster.others, cluster.scene_points)
             if a is not None and len(a)]
    if not extra:
        return obj, normals, np.ones(len(obj), dtype=bool)
    scene = frames.voxelise(np.concatenate(extra), cfg.voxel_size)
    lo, hi = obj.min(axis=0) - cfg.scene_margin, obj.max(axis=0) + cfg.scene_margin
    scene = scene[((scene >= lo) & (scene <= hi)).all(axis=1)]
    scene = scene[frames.signed_height(scene, cluster.plane) > TABLE_BAND]
    scene = scene[~_near(scene, obj, OBJECT_RADIUS)]
    cloud = np.concatenate([obj, scene])
    cloud_normals = np.concatenate([normals, np.zeros_like(scene)])
    is_object = np.concatenate([np.ones(len(obj), dtype=bool), np.zeros(len(scene), dtype=bool)])
    return cloud, cloud_normals, is_object


def _near(points: np.ndarray, ref: np.ndarray, radius: float) -> np.ndarray:
    """Return which ``points`` lie in a ``radius`` cell of ``ref`` or one next to it (a hash, no KD-tree)."""
    if len(points) == 0 or len(ref) == 0:
        return np.zeros(len(points), dtype=bool)
    offsets = np.array([[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])
    ref_keys = (np.floor(ref / radius).astype(np.int64)[:, None, :] + offsets[None]).reshape(-1, 3)
    return np.isin(_encode(np.floor(points / radius).astype(np.int64)), _encode(ref_keys))


def _encode(keys: np.ndarray) -> np.ndarray:
    return (keys[:, 0] + 2**20) * 2**42 + (keys[:, 1] + 2**20) * 2**21 + (keys[:, 2] + 2**20)


def _subset(checked: filters.Checked, ok: np.ndarray) -> filters.Checked:
    return filters.Checked(**{k: getattr(checked, k)[ok] for k in checked.__dataclass_fields__})


def _replace_rows(checked: filters.Checked, rows: np.ndarray, new: filters.Checked) -> filters.Checked:
    """Return ``checked`` with its ``rows`` taken from ``new`` (one entry per row)."""
    fields = {k: getattr(checked, k).copy() for k in filters.Checked.__dataclass_fields__}
    for k in fields:
        fields[k][rows] = getattr(new, k)
    return filters.Checked(**fields)


def _merge(parts: list, cluster: Cluster, cfg: GraspConfig, hand: HandGeometry) -> GraspSet:
    """Concatenate chunk results, canonicalise the symmetric closing axis and score."""
    if not parts or sum(len(p[0]) for p in parts) == 0:
        return _empty({})
    rot = np.concatenate([p[0] for p in parts])
    pos = np.concatenate([p[1] for p in parts])
    checked = filters.Checked(**{k: np.concatenate([getattr(p[2], k) for p in parts])
                                 for k in filters.Checked.__dataclass_fields__})
    rot = _canonical(rot, pos)
    centroid = np.asarray(cluster.points, dtype=np.float64).mean(axis=0)
    terms = scoring.score_terms(rot, pos, checked, hand, cfg, centroid)
    return GraspSet(rotation=rot, position=pos, width=checked.width, score=scoring.combine(terms, cfg), terms=terms)


def _canonical(rot: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Turn each hand by pi about its approach where needed so that equal grasps have one pose.

    The gripper is symmetric about its approach axis.  Keep x pointing up when
    it is clearly tilted, else pointing away from the arm base (deterministic).
    """
    x = rot[:, :, 0]
    radial = np.zeros_like(pos)
    radial[:, :2] = pos[:, :2]
    key = np.where(np.abs(x[:, 2]) > 0.1, x[:, 2], np.einsum("ij,ij->i", x, radial))
    flip = key < 0.0
    out = rot.copy()
    out[flip, :, 0] *= -1.0
    out[flip, :, 1] *= -1.0
    return out


def _grasp(found: GraspSet, i: int, score: float, config: str) -> Grasp:
    m = np.eye(4)
    m[:3, :3] = found.rotation[i]
    m[:3, 3] = found.position[i]
    ax, ay, az = (float(v) for v in found.rotation[i][:, 2])
    return Grasp(pose=Pose.from_matrix(m), width=float(found.width[i]), score=float(score),
                 approach=(ax, ay, az), config=config)


def _empty(stats: dict[str, float]) -> GraspSet:
    z = np.zeros(0)
    return GraspSet(rotation=np.zeros((0, 3, 3)), position=np.zeros((0, 3)), width=z, score=z,
                    terms={k: z for k in scoring.TERMS}, stats=dict(stats, valid=0.0))


def _no_grasp_message(cluster: Cluster, cfg: GraspConfig, stats: dict[str, float]) -> str:
    counts = ", ".join(f"{k} {int(v)}" for k, v in stats.items() if k != "search_ms")
    return (f"no valid grasp of '{cluster.label}' with config '{cfg.name}' ({counts}); try another config"
            " (top, frontal, shelf), a fresh cloud from closer, or check that the cluster is the object")
