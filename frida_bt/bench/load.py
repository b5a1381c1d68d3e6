"""Tree loading speed: a generated tree of N siblings, loaded and validated.

    frida-bt bench load --nodes 10000 --json -

Writes a tree file whose root is one sequence of ``--nodes`` unnamed leaves
of the same type (the worst case for naming: every sibling needs a ``_n``
suffix), then times :func:`frida_bt.trees.validate_file` on it (load, plan
and dataflow checks) ``--repeat`` times and reports the median.  ``us_per_node``
staying flat as N grows shows that loading is linear.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bench's flags."""
    parser.add_argument("--nodes", type=int, default=1000, help="siblings under the root sequence")
    parser.add_argument("--leaf", default="open_gripper", help="the behaviour every sibling is")
    parser.add_argument("--repeat", type=int, default=3, help="validations timed (the median is reported)")


def tree_text(nodes: int, leaf: str) -> str:
    """Return a tree file with one sequence of ``nodes`` unnamed ``leaf`` siblings."""
    lines = ["tree: load_bench", "root:", "  sequence:"]
    lines += [f"    - {leaf}"] * nodes
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Validate the generated tree ``args.repeat`` times; return the median wall time."""
    from frida_bt.errors import UsageError
    from frida_bt.trees import validate_file

    if args.nodes < 1 or args.repeat < 1:
        raise UsageError("--nodes and --repeat must be at least 1")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "load_bench.yaml"
        path.write_text(tree_text(args.nodes, args.leaf))
        times, problems = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            problems = validate_file(path)
            times.append(time.perf_counter() - t0)
    if problems:
        raise UsageError(f"the generated tree is not valid: {problems[0]}")
    median = statistics.median(times)
    return {"bench": "load", "nodes": args.nodes, "leaf": args.leaf, "repeat": args.repeat,
            "validate_s": round(median, 4), "max_s": round(max(times), 4),
            "us_per_node": round(median / args.nodes * 1e6, 2)}
