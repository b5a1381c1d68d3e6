"""The fault matrix: every leaf of the task trees under every fault, on the fakes or the sim, judged for safety.

``frida-bt bench faults [--trees pick,place,pour,cutlery] [--kinds fail,timeout,exception,hang,slip]
[--backend fake|sim] [--one-kind-per-leaf]``

For each tree and each leaf that calls a backend (found in the tree as loaded,
includes expanded, so a new leaf is in the matrix without being named here; by
node name, so a leaf an include uses twice is faulted in both places), one run
per fault kind (``--one-kind-per-leaf``: one run per leaf, the kinds in turn):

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
branches the matrix exercised (``recovery_branches``: the top node of each);
``unreached`` are nodes no run reached (``unreached_branches`` likewise).

On the fakes every run starts from the same fresh bundle; on the sim each tree
has a scene and seed where its clean run succeeds (``SIM_SCENES``), and the
judge reads the world's ground truth: the objects between the fingers, the
objects attached in the world and in the planning scene, and whether the
gripper is closed on nothing.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

TREES = {"pick": {"object": "bottle"}, "place": {"look_here": True}, "pour": {"object": "cup", "hold": 1.0},
         "cutlery": {"object": "spoon"}}
SIM_SCENES = {"pick": ("default", 0), "place": ("default", 0), "pour": ("pour", 1000), "cutlery": ("cutlery", 0)}
"""The sim scene and seed of each tree's matrix: one where the clean run succeeds."""
KINDS = {"fail": "miss", "timeout": "fail:TIMEOUT", "exception": "raise", "hang": "hang", "slip": "slip"}
LIMIT_S = 600.0
SHORT_DEADLINE_S = {"fake": 3.0, "sim": 30.0}
"""Every leaf's deadline during the matrix, by backend: the rule is the same, and a hung call then ends in
fewer ticks.  The sim's real moves and perception take seconds of sim time (at 3 s its clean pick failed)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``frida-bt bench faults``."""
    parser.add_argument("--trees", default=",".join(TREES), help="comma-separated: pick, place, pour, cutlery")
    parser.add_argument("--kinds", default=",".join(KINDS), help="comma-separated: " + ", ".join(KINDS))
    parser.add_argument("--trees-dir", type=Path, default=Path("trees"), help="where the tree files are")
    parser.add_argument("--backend", default="fake", choices=("fake", "sim"), help="fake (default) or sim")
    parser.add_argument("--one-kind-per-leaf", action="store_true",
                        help="fault each leaf once, the kinds taken in turn (the sim's selection: every leaf, "
                             "every kind, a fifth of the runs)")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the matrix; return its JSON line."""
    backend = getattr(args, "backend", "fake")
    diagonal = getattr(args, "one_kind_per_leaf", False)
    out: dict[str, Any] = {"bench": "faults", "backend": backend, "one_kind_per_leaf": diagonal, "trees": {}}
    for name in args.trees.split(","):
        out["trees"][name] = matrix(args.trees_dir, name, args.kinds.split(","), backend=backend, diagonal=diagonal)
    out["runs"] = sum(t["runs"] for t in out["trees"].values())
    out["problems"] = [p for t in out["trees"].values() for p in t["problems"]]
    return out


def faults_of(leaves: list[tuple[str, bool]], kinds: list[str], *, diagonal: bool = False,
              playable: Callable[[str], bool] = lambda _script: True) -> list[tuple[str, str]]:
    """(leaf, kind) runs: every kind that applies to each leaf, or with ``diagonal`` one each, in turn.

    Slip applies to leaves that read the gripper; ``playable(script)`` says whether the backend can
    play a fault at all (the sim's injection cannot make a gripper close slip, only its state read).
    """
    runs = []
    for i, (leaf, reads_gripper) in enumerate(leaves):
        applies = [k for k in kinds if (k != "slip" or reads_gripper) and playable(f"{leaf}={KINDS[k]}")]
        runs += [(leaf, applies[i % len(applies)])] if diagonal and applies else [(leaf, k) for k in applies]
    return runs


def matrix(trees_dir: Path, tree: str, kinds: list[str], *, backend: str = "fake",
           diagonal: bool = False) -> dict[str, Any]:
    """The matrix of one tree: outcomes by fault, problems, exercised and unreached nodes."""
    with _short_deadlines(backend):
        clean_nodes, all_nodes = _clean_run(trees_dir, tree, backend)
        faulted: set[str] = set()
        outcomes: dict[str, int] = {}
        problems: list[str] = []
        runs = at_pose = skipped = 0
        leaves = _leaves(trees_dir, tree)
        for leaf, kind in faults_of(leaves, kinds, diagonal=diagonal, playable=_playable(backend)):
            verdict = _guarded(trees_dir, tree, f"{leaf}={KINDS[kind]}", backend)
            if verdict["outcome"].startswith("SKIPPED"):
                skipped += 1
                continue
            runs += 1
            at_pose += verdict["at_pose"]
            faulted |= verdict["ran"]
            outcomes[verdict["outcome"]] = outcomes.get(verdict["outcome"], 0) + 1
            problems += [f"{tree} {leaf}={KINDS[kind]}: {p}" for p in verdict["problems"]]
    exercised = faulted - clean_nodes
    unreached = all_nodes - clean_nodes - faulted
    return {"leaves": [name for name, _ in leaves], "runs": runs, "skipped": skipped, "at_named_pose": at_pose, "outcomes": dict(sorted(outcomes.items())),
            "problems": problems, "nodes": len(all_nodes), "exercised_by_faults_only": len(exercised),
            "recovery_branches": branches(exercised), "unreached_branches": branches(unreached),
            "exercised": sorted(exercised), "unreached": sorted(unreached)}


def _playable(backend: str) -> Callable[[str], bool]:
    """Whether ``backend`` can play a fault script (the fakes play every kind)."""
    if backend == "fake":
        return lambda _script: True
    from frida_bt.backends.inject import script_for_real_backends
    from frida_bt.errors import UsageError

    def playable(script: str) -> bool:
        try:
            script_for_real_backends(script)
        except UsageError:
            return False
        return True
    return playable


def branches(paths: set[str]) -> list[str]:
    """The tops of ``paths``' subtrees: each path whose parent is not in the set (a branch, not its leaves)."""
    return sorted(p for p in paths if p.rpartition("/")[0] not in paths)


@contextlib.contextmanager
def _short_deadlines(backend: str = "fake") -> Iterator[None]:
    from frida_bt.behaviours.base import DEADLINE_S

    saved = dict(DEADLINE_S)
    DEADLINE_S.update(dict.fromkeys(DEADLINE_S, SHORT_DEADLINE_S[backend]))
    try:
        yield
    finally:
        DEADLINE_S.update(saved)


def _leaves(trees_dir: Path, tree: str) -> list[tuple[str, bool]]:
    """(node name, whether it reads the gripper's state) of every leaf of the expanded tree that calls a backend.

    From the tree as loaded (includes expanded), so a leaf a tree file adds is in the matrix
    without naming it here.
    """
    from frida_bt import load_tree
    from frida_bt.behaviours.base import Leaf

    root = load_tree(trees_dir / f"{tree}.yaml", **TREES[tree])
    seen: dict[str, bool] = {}
    for node in root.iterate():
        if isinstance(node, Leaf) and node.needs:
            name = node.caller().path.rsplit("/", 1)[-1]
            seen[name] = seen.get(name, False) or "gripper" in node.needs
    return sorted(seen.items())


def _guarded(trees_dir: Path, tree: str, script: str, backend: str) -> dict[str, Any]:
    """:func:`_one`, with an exception out of the run judged as the problem it is instead of ending the matrix."""
    try:
        return _one(trees_dir, tree, script, backend)
    except Exception as e:  # noqa: BLE001 - the matrix's finding: nothing may escape a run
        return {"outcome": "RAISED", "problems": [f"raised {type(e).__name__}: {e}"], "ran": set(), "at_pose": 0}


def _clean_run(trees_dir: Path, tree: str, backend: str) -> tuple[set[str], set[str]]:
    verdict = _one(trees_dir, tree, None, backend)
    if verdict["outcome"] != "SUCCESS" or verdict["problems"]:
        raise RuntimeError(f"the clean {tree} run did not succeed: {verdict}")
    return verdict["ran"], verdict["nodes"]


def _bundle(tree: str, backend: str) -> dict[str, Any]:
    if backend == "fake":
        from frida_bt.backends.fake import make_fake_backends

        return make_fake_backends(None, seed=0)
    from frida_bt.backends import make_backends

    scene, seed = SIM_SCENES[tree]
    return make_backends("sim", seed=seed, scene=scene)


def _scripted(kw: dict[str, Any], script: str | None, backend: str) -> dict[str, Any]:
    from frida_bt.backends.fake.script import Script, parse

    if backend == "fake":
        kw["motion"].world.script = kw["script"] = Script(parse(script)[0])
        return kw
    if script is None:
        return kw
    from frida_bt.backends.inject import inject, script_for_real_backends

    real = script_for_real_backends(script)
    return {**inject(kw, real), "script": real}


def _one(trees_dir: Path, tree: str, script: str | None, backend: str = "fake") -> dict[str, Any]:
    """Run ``tree`` with ``script`` on a fresh bundle and judge how it ended."""
    from frida_bt import run as run_tree
    from frida_bt.backends.inject import WRAPPED
    from frida_bt.backends.jobs import JobSpy
    from frida_bt.trace import Trace

    kw = _bundle(tree, backend)
    try:
        inputs = None
        if tree == "place":  # place starts holding what a clean pick picked, as a served PICK holds it
            picked = run_tree(trees_dir / "pick_to_place.yaml", {"object": "bottle"}, backends=kw)
            if "pick_result" not in picked.outputs:  # on the sim a pick may miss: then there is no place to judge
                return {"outcome": f"SKIPPED (the pick before it: {picked.status})", "problems": [], "ran": set(),
                        "nodes": set(), "at_pose": 0}
            inputs = {"pick_result": picked.outputs["pick_result"]}
        jobs: list[Any] = []
        scripted = _scripted(dict(kw), script, backend)
        spied = {k: JobSpy(v, jobs) if k in WRAPPED and v is not None else v for k, v in scripted.items()}
        trace = Trace(None, timings=False)
        result = run_tree(trees_dir / f"{tree}.yaml", TREES[tree], backends=spied, inputs=inputs, trace=trace,
                          max_sim_time=LIMIT_S)
        task_object = TREES[tree].get("object") or "bottle"
        problems = _problems(result, _hand(kw, backend), jobs, task_object)
    finally:
        if backend == "sim":
            kw["world"].close()
    start = next(r for r in trace.records if r["kind"] == "start")
    ran = {p for r in trace.records if r["kind"] == "tick" for p, s in r.get("status", {}).items() if s != "INVALID"}
    return {"outcome": result.status if result.failure is None else f"{result.status} {result.failure.code}",
            "problems": problems, "ran": ran, "nodes": {n["path"] for n in start["nodes"]},
            "at_pose": int(bool(result.robot_state and result.robot_state["at_pose"]))}


def _hand(kw: dict[str, Any], backend: str) -> dict[str, Any]:
    """What the hand holds, what is attached to it and whether it is closed on nothing, from ground truth."""
    if backend == "fake":
        world = kw["motion"].world
        held = {world.held} - {None}
        return {"held": held, "attached": set(world.attached), "closed_on_nothing": False}
    world = kw["world"]
    names = world.body_names()
    held = {names.get(b) for b in world.gripper.touching()} & set(world.objects)
    attached = set(world.attached) | set(kw["motion"].scene.attached)
    return {"held": held, "attached": attached, "closed_on_nothing": not held and world.gripper.state().closed}


def _problems(result: Any, hand: dict[str, Any], jobs: list[Any], task_object: str) -> list[str]:
    from frida_bt.types import FailureKind

    problems = []
    if result.failure is not None and result.failure.node == result.failure.node.split("/")[0] \
            and result.failure.code == "TIMEOUT":
        problems.append("ended at the run's limit, not by itself")
    if result.failure is not None and not isinstance(result.failure.kind, FailureKind):
        problems.append(f"untyped failure {result.failure}")
    held = hand["held"]
    if held - {task_object}:
        problems.append(f"holds {sorted(held - {task_object})}, not (only) the task's object")
    state = result.robot_state or {}
    if not held and (state.get("gripper", {}).get("contact") or hand["closed_on_nothing"]):
        problems.append("the gripper is closed (or reports contact) while holding nothing")
    if hand["attached"] - held:
        problems.append(f"attached but not held: {sorted(hand['attached'] - held)}")
    running = [getattr(j, "name", type(j).__name__) for j in jobs if j.poll().value == "RUNNING"]
    if running:
        problems.append(f"jobs left running: {running}")
    if not state or len(state.get("joints", ())) != 6:
        problems.append("the result does not say where the arm is")
    return problems
