"""IK speed and success on reachable poses of the xArm6's grasp frame.

    frida-bt bench ik --n 1000 --json -

Targets are the grasp-frame poses of ``--n`` uniform configurations within the
planning limits (so every target is reachable, within limits); with
``--collision`` only collision-free configurations against a tabletop scene
are drawn and IK must return a collision-free solution.  Every solve starts
from FRIDA's ``table_stare`` pose, as a pick does, and may restart from random
configurations (one seeded generator).  ``tabletop`` (without
``--collision``, where some of its targets would lie inside obstacles)
repeats the measurement on top-down grasp poses over the table.  A solve succeeds within 0.1 mm and
1 mrad.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from frida_bt.constants import NAMED_POSES


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bench's flags."""
    parser.add_argument("--n", type=int, default=1000, help="target poses")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--collision", action="store_true", help="collision-aware IK against a tabletop scene")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Solve every target once; return success rate and time percentiles."""
    from frida_bt.backends.motion.collision import CollisionChecker
    from frida_bt.backends.motion.ik import IKSolver
    from frida_bt.backends.motion.robot_model import RobotModel
    from frida_bt.backends.motion.scene import PlanningScene
    from frida_bt.bench.plan import tabletop_objects

    robot = RobotModel.load()
    scene = PlanningScene()
    if args.collision:
        scene.add(tabletop_objects())
    checker = CollisionChecker(robot, scene)
    ik = IKSolver(robot)
    rng = np.random.default_rng(args.seed)
    seed = np.array(NAMED_POSES["table_stare"])
    valid = checker.valid if args.collision else None
    targets = []
    while len(targets) < args.n:
        q = robot.random_configuration(rng)
        if valid is None or valid(q):
            targets.append(robot.fk(q))
    out = {"bench": "ik", "n": args.n, "seed": args.seed, "collision": bool(args.collision),
           **_measure(ik, targets, seed, rng, valid)}
    if not args.collision:  # with obstacles some top-down targets lie inside them: not all reachable
        out["tabletop"] = _measure(ik, _tabletop_targets(rng, max(1, args.n // 5)), seed, rng, valid)
    return out


def _measure(ik: Any, targets: list[np.ndarray], seed: np.ndarray, rng: np.random.Generator,
             valid: Any) -> dict[str, Any]:
    times, ok, attempts, pos_err = [], 0, [], []
    for target in targets:
        t0 = time.perf_counter()
        result = ik.solve(target, seed, rng=rng, valid=valid)
        times.append((time.perf_counter() - t0) * 1e3)
        ok += int(result.success)
        attempts.append(result.attempts)
        if result.success:
            pos_err.append(float(np.linalg.norm(ik.robot.fk(result.q)[:3, 3] - target[:3, 3])))
    ms = np.array(times)
    return {
        "n": len(targets),
        "success_rate": round(ok / len(targets), 4),
        "p50_ms": round(float(np.percentile(ms, 50)), 3),
        "p95_ms": round(float(np.percentile(ms, 95)), 3),
        "p99_ms": round(float(np.percentile(ms, 99)), 3),
        "mean_attempts": round(float(np.mean(attempts)), 2),
        "max_position_error_mm": round(1e3 * max(pos_err, default=0.0), 4),
    }


def _tabletop_targets(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Top-down grasp poses over the table: x in [-0.25, 0.25], y in [-0.6, -0.3], z in [0.03, 0.3]."""
    out = []
    for _ in range(n):
        yaw = rng.uniform(-np.pi, np.pi)
        c, s = np.cos(yaw), np.sin(yaw)
        pose = np.eye(4)
        # +z of the grasp frame points down (approach), rotated about the vertical by yaw.
        pose[:3, :3] = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
        pose[:3, 3] = [rng.uniform(-0.25, 0.25), rng.uniform(-0.6, -0.3), rng.uniform(0.03, 0.3)]
        out.append(pose)
    return out
