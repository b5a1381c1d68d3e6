"""Pick perception speed on ZED-720p-sized clouds, with an uncropped peer, and cluster recovery.

    frida-bt bench perception --points 921600 --json -

Times :func:`frida_bt.backends.perception.pick.segment` (crop, plane, voxel,
DBSCAN, choice of cluster) on organised synthetic clouds of ``--points``
points (a 16:9 image; 921,600 = 1280x720, every pixel valid), ray-cast from
seeded table-top scenes with a distractor 2 cm from the target.  ``peer``
runs the same steps without cropping first.  ``--iou-scenes N`` also
measures how often the target's cluster is recovered (IoU >= 0.8 against
the ray-cast labels) over N seeded scenes; ``--sim`` measures that on
SimWorld scenes instead (pybullet camera, segmentation as ground truth).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
from typing import Any

import numpy as np

from frida_bt.backends.perception import cloud, pick
from frida_bt.backends.perception import synthetic as syn
from frida_bt.backends.perception.config import PickConfig
from frida_bt.errors import BackendError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bench's flags."""
    parser.add_argument("--points", type=int, default=921_600, help="points per cloud (a 16:9 organised image)")
    parser.add_argument("--runs", type=int, default=40, help="timed runs per variant")
    parser.add_argument("--scenes", type=int, default=8, help="distinct scenes the timed runs cycle through")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2, help="open3d threads")
    parser.add_argument("--iou-scenes", type=int, default=0, help="also measure cluster recovery over N scenes")
    parser.add_argument("--sim", action="store_true", help="measure recovery on SimWorld scenes (pybullet)")
    parser.add_argument("--gap", type=float, default=0.02, help="target-to-distractor gap, metres")
    parser.add_argument("--primitives", type=int, default=0,
                        help="also compare collision primitives (auto/box/spheres) on N scenes")


def _frame(seed: int, width: int, height: int, gap: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An organised cloud (NaN rows kept), its labels, and the detected point on the target."""
    rng = np.random.default_rng(seed)
    scene, target = syn.tabletop_scene(rng, distractors=3, gap=gap)
    t = scene.shapes[0]
    camera = syn.look_at(syn.TABLE_STARE_EYE, (t.x, t.y, 0.0))
    intr = syn.zed_intrinsics(width, height)
    depth, labels = syn.render(scene, camera, intr, rng, noise=0.001)
    points = cloud.organised_points(depth, intr, camera)  # all H*W rows; invalid pixels are NaN rows
    obj = points[labels.ravel() == target]
    point = obj[np.argmin(np.linalg.norm(obj - np.median(obj, axis=0), axis=1))]
    return points, labels.ravel() == target, point


def _iou(pred_idx: np.ndarray, truth: np.ndarray) -> float:
    pred = np.zeros(len(truth), dtype=bool)
    pred[pred_idx] = True
    union = int((pred | truth).sum())
    return float((pred & truth).sum()) / union if union else 0.0


def _time(frames: list[Any], config: PickConfig, runs: int) -> dict[str, Any]:
    times, cpu, ious = [], [], []
    for i in range(runs):
        points, truth, point = frames[i % len(frames)]
        start, start_cpu = time.perf_counter(), time.process_time()
        try:
            ious.append(_iou(pick.segment(points, tuple(point), config, seed=i).object_idx, truth))
        except BackendError:
            ious.append(0.0)
        times.append((time.perf_counter() - start) * 1000.0)
        cpu.append((time.process_time() - start_cpu) * 1000.0)
    # CPU time (all threads of this process) is less disturbed by other load than wall time.
    return {"n": runs, "p50_ms": round(float(np.percentile(times, 50)), 2),
            "p95_ms": round(float(np.percentile(times, 95)), 2),
            "cpu_p50_ms": round(float(np.percentile(cpu, 50)), 2),
            "success_rate": round(float(np.mean(np.array(ious) >= 0.8)), 4)}


def _recovery(ious: list[float]) -> dict[str, Any]:
    a = np.array(ious)
    return {"iou_scenes": len(a), "iou_success_rate": round(float(np.mean(a >= 0.8)), 4),
            "iou_min": round(float(a.min()), 4), "iou_p05": round(float(np.percentile(a, 5)), 4),
            "iou_median": round(float(np.median(a)), 4)}


def _synthetic_recovery(n: int, seed: int, gap: float) -> dict[str, Any]:
    ious = []
    for s in range(n):
        points, truth, point = _frame(seed + 10_000 + s, 640, 360, gap)
        try:
            ious.append(_iou(pick.segment(points, tuple(point), PickConfig(), seed=s).object_idx, truth))
        except BackendError:
            ious.append(0.0)
    return _recovery(ious)


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Time pick perception with and without cropping first; optionally measure cluster recovery."""
    cloud.set_threads(args.threads)
    height = int(round(math.sqrt(args.points * 9 / 16)))
    width = args.points // height
    frames = [_frame(args.seed + s, width, height, args.gap) for s in range(args.scenes)]
    config = PickConfig()
    peer_config = dataclasses.replace(config, crop_xy=1e6, crop_z=1e6)
    pick.segment(frames[0][0], tuple(frames[0][2]), config, seed=0)  # warm-up: open3d import, allocations
    out: dict[str, Any] = {"bench": "perception", "points": int(frames[0][0].shape[0]),
                           "image": f"{width}x{height}", "threads": args.threads,
                           "load_avg_1m": round(os.getloadavg()[0], 2)}  # the machine is shared: say how busy
    out.update(_time(frames, config, args.runs))
    peer = _time(frames, peer_config, args.runs)
    peer["name"] = "same steps without cropping first"
    peer["ratio_p50"] = round(peer["p50_ms"] / max(out["p50_ms"], 1e-9), 2)
    out["peer"] = peer
    if args.primitives:
        out["primitives"] = compare_primitives(args.primitives, args.seed)
    if args.iou_scenes:
        if args.sim:
            out["recovery"] = {"source": "sim", **_recovery(sim_recovery(args.iou_scenes, args.seed))}
        else:
            out["recovery"] = {"source": "synthetic", "gap_m": args.gap,
                               **_synthetic_recovery(args.iou_scenes, args.seed, args.gap)}
    return out


SIM_SCENE = {
    "name": "iou", "clutter": "high",  # 1.2 cm between footprint circles: closer than the 2 cm asked for
    "objects": [{"kind": "bottle"}, {"kind": "can"}, {"kind": "cup"}, {"kind": "juice_box"}],
    "distractors": {"count": [1, 2], "kinds": ["apple", "sponge", "mug"]},
}
"""Sim scenes for the recovery measurement: every visible object is a target in turn."""


def sim_recovery(n: int, seed: int) -> list[float]:
    """IoU of the recovered cluster against the segmentation mask, per visible object, over ``n`` worlds."""
    from frida_bt.backends.sim.world import SimConfig, SimWorld

    ious = []
    for s in range(n):
        with SimWorld(SimConfig(scene=SIM_SCENE, seed=seed + s)) as world:
            frame = world.camera.capture()
            points = world.camera.point_cloud(frame)
            valid = np.isfinite(frame.depth) & (frame.segmentation != world.robot.body)
            seg = frame.segmentation[valid]
            labels = [o.label for o in world.objects.values()]
            for obj in world.objects.values():
                det = world.detector.detect(frame, obj.label)
                # Two objects with one label: the detector answers for the nearer, so skip both.
                if det is None or labels.count(obj.label) > 1 or int((seg == obj.body_id).sum()) < 200:
                    continue
                try:
                    found = pick.segment(points, det.point.xyz, PickConfig(), seed=s)
                    ious.append(_iou(found.object_idx, seg == obj.body_id))
                except BackendError:
                    ious.append(0.0)
    return ious


def _inside(samples: np.ndarray, obj: Any) -> np.ndarray:
    """Which samples (M, 3) lie inside a CollisionObject (box, cylinder or sphere)."""
    local = (samples - obj.pose.matrix()[:3, 3]) @ obj.pose.matrix()[:3, :3]
    if obj.shape == "box":
        return (np.abs(local) <= np.array(obj.dimensions) / 2).all(axis=1)
    if obj.shape == "cylinder":
        r, h = obj.dimensions
        return (np.hypot(local[:, 0], local[:, 1]) <= r) & (np.abs(local[:, 2]) <= h / 2)
    return np.linalg.norm(local, axis=1) <= obj.dimensions[0]


def _truth_inside(samples: np.ndarray, shape: Any) -> np.ndarray:
    from frida_bt.types import CollisionObject, Pose

    if isinstance(shape, syn.Cylinder):
        obj = CollisionObject("t", "cylinder", Pose((shape.x, shape.y, shape.z0 + shape.height / 2)),
                              (shape.radius, shape.height))
    else:
        q = (0.0, 0.0, math.sin(shape.yaw / 2), math.cos(shape.yaw / 2))
        obj = CollisionObject("t", "box", Pose((shape.x, shape.y, shape.z0 + shape.size[2] / 2), q), shape.size)
    return _inside(samples, obj)


def compare_primitives(n: int, seed: int) -> dict[str, Any]:
    """Coverage of the true object volume, excess volume and primitive count for each primitive mode.

    Monte Carlo over a box around the object: coverage = |true & prim| / |true| (1.0 means the
    planner cannot hit the unseen back of the object), excess = |prim - true| / |true|.
    """
    rng = np.random.default_rng(seed)
    rows: dict[str, list[tuple[float, float, int]]] = {"auto": [], "box": [], "spheres": []}
    for s in range(n):
        points, truth, point = _frame(seed + 20_000 + s, 640, 360, 0.05)
        shape = syn.tabletop_scene(np.random.default_rng(seed + 20_000 + s), distractors=3, gap=0.05)[0].shapes[0]
        r = syn.footprint_radius(shape) + 0.05
        top = (shape.height if isinstance(shape, syn.Cylinder) else shape.size[2]) + 0.05
        samples = rng.uniform([shape.x - r, shape.y - r, 0.0], [shape.x + r, shape.y + r, top], (20_000, 3))
        inside = _truth_inside(samples, shape)
        for mode in rows:
            config = dataclasses.replace(PickConfig(), primitive=mode)
            cluster = pick.pick_cluster(points, "obj", tuple(point), config, s)
            prims = [p for p in cluster.primitives if p.id == "obj" or p.id.startswith("obj_")]
            covered = np.zeros(len(samples), dtype=bool)
            for p in prims:
                covered |= _inside(samples, p)
            rows[mode].append((float((covered & inside).sum() / inside.sum()),
                               float((covered & ~inside).sum() / inside.sum()), len(prims)))
    out = {}
    for mode, vals in rows.items():
        a = np.array(vals)
        out[mode] = {"coverage_p50": round(float(np.median(a[:, 0])), 3),
                     "coverage_min": round(float(a[:, 0].min()), 3),
                     "excess_p50": round(float(np.median(a[:, 1])), 3), "count_p50": float(np.median(a[:, 2]))}
    return {"scenes": n, **out}
