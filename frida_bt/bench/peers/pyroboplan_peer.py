"""The pyroboplan peer of the plan bench: its venv, the problem it is given, its summary.

pyroboplan 1.3.1 pins pin==4.0.0 and pulls in drake, so it never enters the
project's environment: :func:`ensure_venv` makes ``--peer-venv`` (default
``.venv-peer``) on first use with the ordinary ``venv`` and ``pip`` clients and
reuses it afterwards.  The peer gets the same URDF, locked gripper, convex
hulls, obstacle boxes, collision pairs (by name, taken from our checker),
joint limits, queries and check resolution; it runs as a subprocess
(``pyroboplan_runner.py``) that reads the problem as JSON on stdin.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

PYROBOPLAN = "pyroboplan==1.3.1"
RUNNER = Path(__file__).with_name("pyroboplan_runner.py")


def ensure_venv(venv: str) -> str:
    """Return the peer venv's python, creating the venv and installing pyroboplan if needed."""
    python = os.path.join(venv, "bin", "python")
    if os.path.exists(python) and _has_pyroboplan(python):
        return python
    if not os.path.exists(python):
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    subprocess.run([python, "-m", "pip", "install", "--quiet", PYROBOPLAN], check=True)
    if not _has_pyroboplan(python):
        raise RuntimeError(f"{venv}: pyroboplan did not install")
    return python


def _has_pyroboplan(python: str) -> bool:
    probe = subprocess.run([python, "-c", "import pyroboplan.planning.rrt"], capture_output=True)
    return probe.returncode == 0


def problem(robot: Any, checker: Any, scene: Any, queries: list, resolution: float, seed: int) -> dict[str, Any]:
    """The JSON problem for the runner: everything it needs to rebuild our model and scene."""
    from frida_bt.backends.motion.robot_model import GRIPPER_JOINTS, default_urdf

    urdf, dirs = default_urdf()
    boxes = []
    for obj in scene.objects.values():
        if obj.shape != "box":
            raise ValueError(f"the pyroboplan peer takes boxes only; '{obj.id}' is a {obj.shape}")
        boxes.append({"name": obj.id, "size": [d + 2 * scene.padding for d in obj.dimensions],
                      "pose": obj.pose.matrix().tolist()})
    return {"urdf": urdf, "package_dirs": dirs, "locked_joints": list(GRIPPER_JOINTS),
            "gripper_opening": robot.gripper_opening, "boxes": boxes, "pairs": checker.pair_names(),
            "lower": robot.limits.lower.tolist(), "upper": robot.limits.upper.tolist(),
            "queries": [[a.tolist(), b.tolist()] for a, b in queries], "resolution": resolution,
            "seed": seed, "max_planning_time": 10.0, "shortcut_iters": 100}


def run_peer(robot: Any, checker: Any, scene: Any, queries: list, resolution: float,
             args: argparse.Namespace, seed: int) -> dict[str, Any]:
    """Run pyroboplan on ``queries``; return the raw measurements ``plan.summary`` takes."""
    from frida_bt.bench.plan import new_raw

    python = ensure_venv(args.peer_venv)
    spec = json.dumps(problem(robot, checker, scene, queries, resolution, seed))
    done = subprocess.run([python, str(RUNNER)], input=spec, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"the pyroboplan runner failed ({done.returncode}):\n{done.stderr[-2000:]}")
    raw = new_raw()
    raw["notes"] = {line for line in done.stderr.splitlines() if line and "leaked" not in line}
    for r in json.loads(done.stdout):
        if not r["success"]:
            continue
        raw["checks"] += r["checks"]
        raw["busy"] += r["seconds"]
        raw["total"].append(r["total_ms"])
        raw["cpu"].append(r["cpu_ms"])
        raw["plan"].append(r["plan_ms"])
        raw["valid"].append(r["valid"])
        path = np.array(r["path"])
        raw["lengths"].append(float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()))
    return raw


def describe(raw: dict[str, Any]) -> dict[str, Any]:
    """The peer's name and setting for the JSON line."""
    return {"name": PYROBOPLAN,
            "setting": "rrt_connect + bidirectional, max_connection_dist=inf, goal bias 0.15, shortcut_path 100 iters"}
