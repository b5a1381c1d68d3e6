"""Soak: many runs in one process; what grows.

``frida-bt bench soak --runs N [--backend fake|sim] [--tree trees/pick.yaml] [k=v ...] --json PATH|-``

Runs the tree N times with seeds 0..N-1 and records, after the first run and
after the last: resident memory (VmRSS), open file descriptors, threads,
connected pybullet clients and py_trees blackboard keys and clients.  A leak
shows as growth that keeps up with N (``rss_growth_mb_per_100_runs`` is
measured from the first run on, so imports and first-use caches are not in it).
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
from typing import Any

from frida_bt.bench import add_tree_arguments, tree_params


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``frida-bt bench soak``."""
    parser.add_argument("--runs", type=int, default=50, help="runs in this process")
    parser.add_argument("--backend", default="fake", help="fake | sim")
    add_tree_arguments(parser)


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the soak; return its JSON line."""
    from frida_bt import runtime
    from frida_bt.errors import UsageError

    if args.runs < 2:
        raise UsageError("--runs: a soak needs at least 2 runs")
    params = tree_params(args)
    samples, ok = [], 0
    for seed in range(args.runs):
        result = runtime.run(args.tree, params, backends=args.backend, seed=seed)
        ok += result.ok
        if seed in (0, args.runs - 1):
            samples.append(_sample())
    first, last = samples
    return {"bench": "soak", "backend": args.backend, "tree": str(args.tree), "runs": args.runs, "ok": ok,
            **{k: [first[k], last[k]] for k in first},
            "rss_growth_mb_per_100_runs": round((last["rss_mb"] - first["rss_mb"]) * 100 / (args.runs - 1), 2)}


def _sample() -> dict[str, Any]:
    import py_trees

    store = py_trees.blackboard.Blackboard
    return {"rss_mb": round(_status_kb("VmRSS") / 1024, 1), "fds": len(os.listdir("/proc/self/fd")),
            "threads": threading.active_count(), "pybullet_clients": _pybullet_clients(),
            "blackboard_keys": len(store.storage), "blackboard_clients": len(store.clients)}


def _status_kb(field: str) -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return float(line.split()[1])
    return 0.0


def _pybullet_clients() -> int:
    p = sys.modules.get("pybullet")
    if p is None:
        return 0
    return sum(bool(p.getConnectionInfo(physicsClientId=i)["isConnected"]) for i in range(16))
