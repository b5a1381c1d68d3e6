"""Joint-space planning on tabletop queries whose straight line collides, vs pyroboplan.

    frida-bt bench plan --n 200 --vs pyroboplan --json -

Scene: the sim's table, a wall, a pillar and a low box on it.  We plan with
PlannedMotion's 5 mm padding (``--padding``); every path, ours and the
peer's, is judged on the unpadded boxes the peer plans with.  Queries: pairs
of collision-free IK solutions of grasp-frame poses over the table (tilted up
to 60 deg from top-down, any yaw) whose straight joint-space segment collides
at the check resolution.  Seeded: the same ``--seed`` gives the same queries.

``p50_ms`` / ``p95_ms``: time to a validated, smoothed path ready to time and
execute (the pipeline ``PlannedMotion`` runs: RRTConnect, budgeted shortcuts,
OMPL ``check()``); ``plan_p50_ms``: RRTConnect alone (0 when the straight
line is free; here it never is).  Times are over every query that returned
a path.  ``checks_per_s``: states checked per second of pipeline time.  Every
output path is re-checked densely (``recheck_resolution``) and an invalid one
counts as a failure in ``success_rate``.

``--vs pyroboplan`` runs pyroboplan 1.3.1 in its own venv (``--peer-venv``,
made on first use) on the same model, pairs, obstacles and queries, at the
same check resolution, with its best setting (RRT-Connect, unbounded extend
step) and its own ``shortcut_path``; its shortcut output is re-checked and an
invalid path counts as a failure.  ``peer`` has the same keys.  Ours and the
peer take turns every ``--chunk`` queries, each chunk in a fresh child
process on both sides, so that both run under the same load and the same
scheduling on a shared machine.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from frida_bt.bench._latency import histogram
from frida_bt.types import CollisionObject, Pose

RESOLUTION = 0.02
"""Collision-check resolution along edges, rad (both planners)."""


def tabletop_objects() -> list[CollisionObject]:
    """The bench's scene: the sim's default table plus three obstacles on it."""
    return [
        CollisionObject("table", "box", Pose((0.0, -0.535, -0.025)), (1.2, 0.83, 0.05)),
        CollisionObject("wall", "box", Pose((0.0, -0.45, 0.15)), (0.04, 0.30, 0.30)),
        CollisionObject("pillar", "box", Pose((0.28, -0.33, 0.2)), (0.08, 0.08, 0.40)),
        CollisionObject("low_box", "box", Pose((-0.22, -0.40, 0.05)), (0.12, 0.12, 0.10)),
    ]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bench's flags."""
    parser.add_argument("--n", type=int, default=200, help="queries")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--vs", choices=["pyroboplan"], default=None, help="also run a peer planner")
    parser.add_argument("--planning-time", type=float, default=1.0, help="seconds per attempt")
    parser.add_argument("--peer-venv", default=".venv-peer", help="the peer's virtualenv (made when missing)")
    parser.add_argument("--recheck-resolution", type=float, default=0.005, help="dense re-check, rad")
    parser.add_argument("--padding", type=float, default=0.005, help="our planning padding, metres")
    parser.add_argument("--chunk", type=int, default=20, help="queries per turn when ours and the peer alternate")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Make the queries, run our pipeline on each (and the peer), return the JSON line."""
    from frida_bt.backends.motion.collision import CollisionChecker
    from frida_bt.backends.motion.ik import IKSolver
    from frida_bt.backends.motion.ompl_planner import OMPLPlanner
    from frida_bt.backends.motion.robot_model import RobotModel
    from frida_bt.backends.motion.scene import PlanningScene

    robot = RobotModel.load()
    # We plan with PlannedMotion's 5 mm padding and judge every output on the true boxes, which
    # is also what the peer plans and is judged on: padding only makes our problem harder.
    scene, truth = PlanningScene(padding=args.padding), PlanningScene(padding=0.0)
    scene.add(tabletop_objects())
    truth.add(tabletop_objects())
    checker, judge = CollisionChecker(robot, scene), CollisionChecker(robot, truth)
    rng = np.random.default_rng(args.seed)
    queries = make_queries(robot, IKSolver(robot), checker, rng, args.n, blocked_by=judge)
    planner = OMPLPlanner(robot, checker, resolution=RESOLUTION)
    # Ours and the peer take turns chunk by chunk, so that both see the same machine load.
    chunk = len(queries) if args.vs is None else max(1, args.chunk)
    ours, peer = new_raw(), new_raw()
    for start in range(0, len(queries), chunk):
        part = queries[start:start + chunk]
        if args.vs is None:
            merge(ours, _run_ours(checker, judge, planner, part, rng, args))
        else:  # both sides as fresh processes: the scheduler favours a newly woken one
            merge(ours, _ours_in_subprocess(part, args, seed=args.seed + start))
        if args.vs == "pyroboplan":
            from frida_bt.bench.peers import pyroboplan_peer

            merge(peer, pyroboplan_peer.run_peer(robot, judge, truth, part, RESOLUTION, args, seed=args.seed + start))
    out: dict[str, Any] = {"bench": "plan", "n": args.n, "seed": args.seed, "resolution": RESOLUTION,
                           "padding": args.padding, "recheck_resolution": args.recheck_resolution,
                           **summary(ours, len(queries))}
    if args.vs == "pyroboplan":
        from frida_bt.bench.peers.pyroboplan_peer import describe

        out["peer"] = {**summary(peer, len(queries)), **describe(peer)}
        if out["peer"]["p50_ms"]:
            out["speedup_p50"] = round(out["peer"]["p50_ms"] / max(out["p50_ms"], 1e-9), 1)
            out["speedup_cpu_p50"] = round(out["peer"]["cpu_p50_ms"] / max(out["cpu_p50_ms"], 1e-9), 1)
    out["latency"] = {"frida": histogram(ours["total"])}
    if args.vs == "pyroboplan":
        out["latency"][out["peer"]["name"]] = histogram(peer["total"])
    return out


def _ours_in_subprocess(queries: list, args: argparse.Namespace, seed: int) -> dict[str, Any]:
    """Run our pipeline on ``queries`` in a child process, as the peer runs, and return its raw dict."""
    import json
    import subprocess
    import sys

    spec = {"queries": [[a.tolist(), b.tolist()] for a, b in queries], "seed": seed, "padding": args.padding,
            "planning_time": args.planning_time, "recheck_resolution": args.recheck_resolution}
    done = subprocess.run([sys.executable, "-c", "from frida_bt.bench.plan import worker; worker()"],
                          input=json.dumps(spec), capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"the plan worker failed ({done.returncode}):\n{done.stderr[-2000:]}")
    raw = json.loads(done.stdout)
    raw["notes"] = set(raw["notes"])
    return raw


def worker() -> None:
    """Child-process side of :func:`_ours_in_subprocess`: JSON spec on stdin, raw dict on stdout."""
    import json
    import sys

    from frida_bt.backends.motion.collision import CollisionChecker
    from frida_bt.backends.motion.ompl_planner import OMPLPlanner
    from frida_bt.backends.motion.robot_model import RobotModel
    from frida_bt.backends.motion.scene import PlanningScene

    spec = json.load(sys.stdin)
    robot = RobotModel.load()
    scene, truth = PlanningScene(padding=spec["padding"]), PlanningScene(padding=0.0)
    scene.add(tabletop_objects())
    truth.add(tabletop_objects())
    checker, judge = CollisionChecker(robot, scene), CollisionChecker(robot, truth)
    args = argparse.Namespace(planning_time=spec["planning_time"], recheck_resolution=spec["recheck_resolution"])
    queries = [(np.array(a), np.array(b)) for a, b in spec["queries"]]
    raw = _run_ours(checker, judge, OMPLPlanner(robot, checker, resolution=RESOLUTION), queries,
                    np.random.default_rng(spec["seed"]), args)
    raw["notes"] = sorted(raw["notes"])
    raw["valid"] = [bool(v) for v in raw["valid"]]
    json.dump(raw, sys.stdout)


def new_raw() -> dict[str, Any]:
    """Empty per-query measurements (see :func:`summary`)."""
    return {"total": [], "cpu": [], "plan": [], "lengths": [], "valid": [], "checks": 0, "busy": 0.0, "notes": set()}


def merge(into: dict[str, Any], more: dict[str, Any]) -> None:
    """Append one chunk's measurements."""
    for key in ("total", "cpu", "plan", "lengths", "valid"):
        into[key].extend(more[key])
    into["checks"] += more["checks"]
    into["busy"] += more["busy"]
    into["notes"] |= more.get("notes", set())


def make_queries(robot: Any, ik: Any, checker: Any, rng: np.random.Generator, n: int,
                 blocked_by: Any = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Pairs of configurations free under ``checker`` whose straight segment collides under ``blocked_by``.

    ``blocked_by`` (default ``checker``) is the unpadded judge in the bench, so that the straight
    line is blocked for the peer too, not only for our padded model.
    """
    blocked_by = checker if blocked_by is None else blocked_by
    configs: list[np.ndarray] = []
    queries: list[tuple[np.ndarray, np.ndarray]] = []
    home = robot.limits.clip(np.array([-np.pi / 2, -1.4, -1.2, 0.0, 0.9, 0.8]))
    while len(queries) < n:
        result = ik.solve(_tabletop_pose(rng), home, rng=rng, valid=checker.valid)
        if not result.success:
            continue
        for other in configs[-20:]:
            if not blocked_by.motion_valid(other, result.q, RESOLUTION):
                queries.append((other, result.q))
                break
        configs.append(result.q)
    return queries[:n]


def _tabletop_pose(rng: np.random.Generator) -> np.ndarray:
    """A grasp-frame pose over the table: approach tilted <= 60 deg from straight down."""
    tilt, azimuth, yaw = rng.uniform(0, np.radians(60)), rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi)
    z = np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), -np.cos(tilt)])
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.999 else np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = np.cos(yaw), np.sin(yaw)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([c * x + s * y, -s * x + c * y, z])
    pose[:3, 3] = [rng.uniform(-0.35, 0.35), rng.uniform(-0.65, -0.25), rng.uniform(0.08, 0.40)]
    return pose


def _run_ours(checker: Any, judge: Any, planner: Any, queries: list, rng: np.random.Generator,
              args: argparse.Namespace) -> dict[str, Any]:
    from frida_bt.backends.motion.pipeline import plan_joint_path
    from frida_bt.backends.motion.smoothing import path_length
    from frida_bt.errors import BackendError

    raw = new_raw()
    for q0, q1 in queries:
        c0 = checker.checks
        t0, p0 = time.perf_counter(), time.process_time()
        try:
            res = plan_joint_path(planner, checker, q0, q1, rng=rng, planning_time=args.planning_time, attempts=1)
        except BackendError as e:
            raw["notes"].add(e.failure.code)
            continue
        elapsed, spent = time.perf_counter() - t0, time.process_time() - p0
        raw["checks"] += checker.checks - c0
        raw["busy"] += elapsed
        raw["total"].append(elapsed * 1e3)
        raw["cpu"].append(spent * 1e3)
        raw["plan"].append(res.plan_time * 1e3)
        raw["lengths"].append(path_length(res.path))
        raw["valid"].append(judge.path_valid(res.path, args.recheck_resolution))
    return raw


def summary(raw: dict[str, Any], n: int) -> dict[str, Any]:
    """The common keys of ours and the peer's results.

    Times are over every query that returned a path (valid or not: an invalid path cost the
    same time); ``success_rate`` counts only valid paths, over all queries.  ``cpu_*`` is the
    process CPU time of the same spans: on a shared machine it stays near the unloaded wall time.
    """
    def pct(values: list[float], q: float) -> float | None:
        return round(float(np.percentile(values, q)), 2) if values else None

    total, valid = raw["total"], raw["valid"]
    ok = [t for t, v in zip(total, valid) if v]
    return {"success_rate": round(sum(valid) / max(n, 1), 4), "returned": len(total),
            "invalid_paths": len(valid) - sum(valid),
            "p50_ms": pct(total, 50), "p95_ms": pct(total, 95), "p50_valid_ms": pct(ok, 50),
            "cpu_p50_ms": pct(raw["cpu"], 50), "cpu_p95_ms": pct(raw["cpu"], 95),
            "plan_p50_ms": pct(raw["plan"], 50), "plan_p95_ms": pct(raw["plan"], 95),
            "checks_per_s": round(raw["checks"] / raw["busy"]) if raw["busy"] > 0 else None,
            "path_length_p50_rad": pct(raw["lengths"], 50), "notes": sorted(raw["notes"])[:5]}
