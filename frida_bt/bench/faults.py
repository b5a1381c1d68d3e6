"""The fault matrix: every leaf of the task trees under every fault, on the fakes, judged for safety.

``frida-bt bench faults [--trees pick,place,pour,cutlery] [--kinds fail,timeout,exception,hang,slip]``

For each tree and each leaf that calls a backend (by node name, so a leaf an
include uses twice is faulted in both places), one run per fault kind:

* ``fail``: the call's own "nothing" failure (``miss``: OBJECT_NOT_FOUND, PLAN_FAILED, ...);
* ``timeout``: the call fails with TIMEOUT;
* ``exception``: the backend raises its BackendError;
* ``hang``: the call never ends (the leaf's deadline must end it);
* ``slip``: a gripper state check sees the object slip (leaves that read the gripper only).

Each run is judged: it ended by itself (not at the run's limit), with SUCCESS
or a typed failure, nothing raised, the gripper holds nothing but the task's
object, nothing is attached that is not held, no Job is left running, and the
result says where the arm is (``robot_state``; ``at_nav`` counts the runs that
ended at a named pose).  ``problems`` lists every run that broke a rule (the
test asserts it is empty).  Nodes that ran only under faults are the recovery
branches the matrix exercised; ``unreached`` are nodes no run reached.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

TREES = {"pick": {"object": "bottle"}, "place": {}, "pour": {"object": "cup", "hold": 1.0},
         "cutlery": {"object": "spoon"}}
KINDS = {"fail": "miss", "timeout": "fail:TIMEOUT", "exception": "raise", "hang": "hang", "slip": "slip"}
LIMIT_S = 600.0
SHORT_DEADLINE_S = 3.0
"""Every leaf's deadline during the matrix: the rule is the same, and hung runs take hundreds of ticks."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``frida-bt bench faults``."""
    parser.add_argument("--trees", default=",".join(TREES), help="comma-separated: pick, place, pour, cutlery")
    parser.add_argument("--kinds", default=",".join(KINDS), help="comma-separated: " + ", ".join(KINDS))
    parser.add_argument("--trees-dir", type=Path, default=Path("trees"), help="where the tree files are")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the matrix; return its JSON line."""
    out: dict[str, Any] = {"bench": "faults", "trees": {}}
    for name in args.trees.split(","):
        out["trees"][name] = matrix(args.trees_dir, name, args.kinds.split(","))
    out["runs"] = sum(t["runs"] for t in out["trees"].values())
    out["problems"] = [p for t in out["trees"].values() for p in t["problems"]]
    return out


def matrix(trees_dir: Path, tree: str, kinds: list[str]) -> dict[str, Any]:
    """The matrix of one tree: outcomes by fault, problems, exercised and unreached nodes."""
    with _short_deadlines():
        clean_nodes, all_nodes = _clean_run(trees_dir, tree)
        faulted: set[str] = set()
        outcomes: dict[str, int] = {}
        problems: list[str] = []
        runs = at_pose = 0
        for leaf, reads_gripper in _leaves(trees_dir, tree):
            for kind in kinds:
                if kind == "slip" and not reads_gripper:
                    continue
                verdict = _one(trees_dir, tree, f"{leaf}={KINDS[kind]}")
                runs += 1
                at_pose += verdict["at_pose"]
                faulted |= verdict["ran"]
                outcomes[verdict["outcome"]] = outcomes.get(verdict["outcome"], 0) + 1
                problems += [f"{tree} {leaf}={KINDS[kind]}: {p}" for p in verdict["problems"]]
    exercised = sorted(faulted - clean_nodes)
    return {"runs": runs, "at_named_pose": at_pose, "outcomes": dict(sorted(outcomes.items())),
            "problems": problems, "nodes": len(all_nodes), "exercised_by_faults_only": len(exercised),
            "exercised": exercised, "unreached": sorted(all_nodes - clean_nodes - faulted)}


@contextlib.contextmanager
def _short_deadlines() -> Iterator[None]:
    from frida_bt.behaviours.base import DEADLINE_S

    saved = dict(DEADLINE_S)
    DEADLINE_S.update(dict.fromkeys(DEADLINE_S, SHORT_DEADLINE_S))
    try:
        yield
    finally:
        DEADLINE_S.update(saved)


def _leaves(trees_dir: Path, tree: str) -> list[tuple[str, bool]]:
    """(node name, whether it reads the gripper's state) of every leaf that calls a backend."""
    from frida_bt import load_tree
    from frida_bt.behaviours.base import Leaf

    root = load_tree(trees_dir / f"{tree}.yaml", **TREES[tree])
    seen: dict[str, bool] = {}
    for node in root.iterate():
        if isinstance(node, Leaf) and node.needs:
            name = node.caller().path.rsplit("/", 1)[-1]
            seen[name] = seen.get(name, False) or "gripper" in node.needs
    return sorted(seen.items())


def _clean_run(trees_dir: Path, tree: str) -> tuple[set[str], set[str]]:
    verdict = _one(trees_dir, tree, None)
    if verdict["outcome"] != "SUCCESS" or verdict["problems"]:
        raise RuntimeError(f"the clean {tree} run did not succeed: {verdict}")
    return verdict["ran"], verdict["nodes"]


def _one(trees_dir: Path, tree: str, script: str | None) -> dict[str, Any]:
    """Run ``tree`` with ``script`` on fresh fakes and judge how it ended."""
    from frida_bt import run as run_tree
    from frida_bt.backends.fake import make_fake_backends
    from frida_bt.backends.fake.script import Script, parse
    from frida_bt.trace import Trace

    kw = dict(make_fake_backends(None, seed=0))  # its script is replaced below
    world = kw["motion"].world
    inputs = None
    if tree == "place":  # place starts holding what a clean pick picked
        picked = run_tree(trees_dir / "pick.yaml", {"object": "bottle"}, backends=kw)
        inputs = {"pick_result": picked.outputs["pick_result"]}
    jobs: list[Any] = []
    make_job = world.job
    world.job = lambda call, effect: jobs.append(make_job(call, effect)) or jobs[-1]
    world.script = kw["script"] = Script(parse(script)[0])
    trace = Trace(None, timings=False)
    result = run_tree(trees_dir / f"{tree}.yaml", TREES[tree], backends=kw, inputs=inputs, trace=trace,
                      max_sim_time=LIMIT_S)
    start = next(r for r in trace.records if r["kind"] == "start")
    ran = {p for r in trace.records if r["kind"] == "tick" for p, s in r.get("status", {}).items() if s != "INVALID"}
    task_object = TREES[tree].get("object") or "bottle"
    return {"outcome": result.status if result.failure is None else f"{result.status} {result.failure.code}",
            "problems": _problems(result, world, jobs, task_object), "ran": ran,
            "nodes": {n["path"] for n in start["nodes"]},
            "at_pose": int(bool(result.robot_state and result.robot_state["at_pose"]))}


def _problems(result: Any, world: Any, jobs: list[Any], task_object: str) -> list[str]:
    from frida_bt.types import FailureKind

    problems = []
    if result.failure is not None and result.failure.node == result.failure.node.split("/")[0] \
            and result.failure.code == "TIMEOUT":
        problems.append("ended at the run's limit, not by itself")
    if result.failure is not None and not isinstance(result.failure.kind, FailureKind):
        problems.append(f"untyped failure {result.failure}")
    if world.held not in (None, task_object):
        problems.append(f"holds '{world.held}', not the task's object")
    state = result.robot_state or {}
    if world.held is None and state.get("gripper", {}).get("contact"):
        problems.append("the gripper reports contact while holding nothing")
    if world.attached - {world.held}:
        problems.append(f"attached but not held: {sorted(world.attached - {world.held})}")
    running = [j.name for j in jobs if j.poll().value == "RUNNING"]
    if running:
        problems.append(f"jobs left running: {running}")
    if not state or len(state.get("joints", ())) != 6:
        problems.append("the result does not say where the arm is")
    return problems
