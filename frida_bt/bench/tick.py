"""Tick overhead: a loaded frida tree against the same structure built directly with py_trees.

The frida tree (default ``trees/pick.yaml``) runs on the fake backends with
one call scripted to ``hang`` (``--hang``, default the gripper's ``close``,
deep inside the grasp loop; every call when the tree never makes that one),
so after a few warm-up ticks it sits in a fixed RUNNING state and every tick
visits the same nodes.  The py_trees
mirror has the same size and visits the same nodes with the same statuses:
composites with the same class, memory and policy, each decorator as the
py_trees decorator that maps its child's status to its own, leaves as
built-ins returning their steady status, and subtrees a steady tick never
reaches as fillers of the same shape (py_trees walks the whole tree every
tick with recursive generators, so both size and depth cost).  Both trees are ticked in
alternating blocks in one process; the figures are medians over blocks of
microseconds per tick.  ``ratio`` = frida / py_trees (target <= 1.05).
``--breakdown`` adds where frida's extra microseconds go, by kind of node
(:mod:`frida_bt.bench._tick_breakdown`).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from frida_bt.bench._latency import histogram
from frida_bt.trees.nodetypes.if_else import IfThenElse

DEFAULT_TREE = Path("trees/pick.yaml")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``frida-bt bench tick``."""
    parser.add_argument("--tree", type=Path, default=DEFAULT_TREE, help="tree file (default trees/pick.yaml)")
    parser.add_argument("params", nargs="*", default=["object=bottle"], help="tree params k=v")
    parser.add_argument("--blocks", type=int, default=60, help="alternating measurement blocks per tree")
    parser.add_argument("--ticks", type=int, default=200, help="ticks per block")
    parser.add_argument("--warmup", type=int, default=5, help="ticks before measuring")
    parser.add_argument("--hang", default="close",
                        help="the fake call that never finishes, fixing the RUNNING state ('all': every call)")
    parser.add_argument("--breakdown", action="store_true",
                        help="also measure where frida's extra microseconds per tick go, by kind of node")


class _Counter(py_trees.visitors.VisitorBase):
    def __init__(self) -> None:
        super().__init__(full=False)
        self.seen: dict[int, Status] = {}

    def initialise(self) -> None:
        self.seen = {}

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        self.seen[id(behaviour)] = behaviour.status


_LEAF = {Status.RUNNING: py_trees.behaviours.Running, Status.FAILURE: py_trees.behaviours.Failure,
         Status.SUCCESS: py_trees.behaviours.Success}

_TRANSFORM = {
    (Status.FAILURE, Status.SUCCESS): py_trees.decorators.FailureIsSuccess,
    (Status.SUCCESS, Status.FAILURE): py_trees.decorators.SuccessIsFailure,
    (Status.RUNNING, Status.SUCCESS): py_trees.decorators.RunningIsSuccess,
    (Status.RUNNING, Status.FAILURE): py_trees.decorators.RunningIsFailure,
    (Status.FAILURE, Status.RUNNING): py_trees.decorators.FailureIsRunning,
    (Status.SUCCESS, Status.RUNNING): py_trees.decorators.SuccessIsRunning,
}
"""py_trees' decorator that maps (child status, decorator status); equal statuses pass through."""


def mirror(node: py_trees.behaviour.Behaviour, seen: dict[int, Status]) -> py_trees.behaviour.Behaviour:
    """Copy ``node`` with py_trees built-ins so that a tick visits the same nodes (``seen``: id -> status).

    Composites keep their class, memory and policy; a decorator becomes the py_trees decorator that
    maps its child's status to its own; a leaf returns its steady status.  Subtrees the steady tick
    never reaches become fillers of the same shape (py_trees walks the whole tree every tick, so size
    and depth matter) that return what lets the warm-up reach the same running node.
    """
    need = Status.FAILURE if isinstance(node, py_trees.composites.Selector) else Status.SUCCESS
    copies = [mirror(c, seen) if id(c) in seen else _filler(c, need) for c in node.children]
    return stand_in(node, seen, copies)


def stand_in(node: py_trees.behaviour.Behaviour, seen: dict[int, Status],
             kids: list[py_trees.behaviour.Behaviour]) -> py_trees.behaviour.Behaviour:
    """The py_trees built-in that does ``node``'s job in a steady tick, over ``kids`` (in the order of
    ``node.children``: their mirrors, or the children themselves when the breakdown swaps one node)."""
    status = seen[id(node)]
    if isinstance(node, py_trees.composites.Parallel):
        return py_trees.composites.Parallel(node.name, policy=node.policy, children=kids)
    if isinstance(node, py_trees.composites.Selector):
        return py_trees.composites.Selector(node.name, memory=node.memory, children=kids)
    if isinstance(node, py_trees.composites.Sequence):
        return py_trees.composites.Sequence(node.name, memory=node.memory, children=kids)
    if isinstance(node, IfThenElse):
        return _mirror_if(node, seen, kids)
    if isinstance(node, py_trees.composites.Composite):
        # frida's guard ticks its condition, then its child, every tick: a reactive sequence (it was
        # mirrored as one leaf, dropping the 8 nodes of the pick's steady path beneath it).
        return py_trees.composites.Sequence(node.name, memory=False, children=kids)
    if len(kids) == 1 and id(node.children[0]) in seen:
        decorator = _TRANSFORM.get((seen[id(node.children[0])], status), py_trees.decorators.PassThrough)
        return decorator(name=node.name, child=kids[0])
    return _LEAF[status](node.name)


def _mirror_if(node: py_trees.behaviour.Behaviour, seen: dict[int, Status],
               copies: list[py_trees.behaviour.Behaviour]) -> py_trees.behaviour.Behaviour:
    """An if that settled: a memory sequence (condition succeeded) or selector (it failed) of the
    condition and the chosen branch, which the steady tick resumes at, then the other branch's filler."""
    # The condition is not ticked again once settled, so the branch the steady tick visits tells the choice.
    then_chosen = id(node.children[1]) in seen
    chosen = 1 if then_chosen else 2
    condition = _filler(node.children[0], Status.SUCCESS if then_chosen else Status.FAILURE)
    kids = [condition, copies[chosen], *(c for i, c in enumerate(copies) if i not in (0, chosen))]
    cls = py_trees.composites.Sequence if then_chosen else py_trees.composites.Selector
    return cls(node.name, memory=True, children=kids)


def _filler(node: py_trees.behaviour.Behaviour, status: Status) -> py_trees.behaviour.Behaviour:
    """A copy of ``node``'s shape (same nodes, same depth) that returns ``status`` if it is ever ticked.

    Depth matters as much as size: py_trees' iterate() is a recursive generator, so walking a
    deep subtree costs more than walking a flat one of the same size.
    """
    kids = [_filler(c, status) for c in node.children]
    if not kids:
        return _LEAF[status](node.name)
    if len(kids) == 1 and not isinstance(node, py_trees.composites.Composite):
        return py_trees.decorators.PassThrough(name=node.name, child=kids[0])
    # All-Success leaves under sequences succeed; all-Failure leaves fail at the first one.
    return py_trees.composites.Sequence(node.name, memory=True, children=kids)


def _depth(node: py_trees.behaviour.Behaviour) -> int:
    return 1 + max((_depth(c) for c in node.children), default=0)


def _script(hang: str) -> str:
    """Every call finishes at once except ``hang`` ('all': every call), which never finishes."""
    from frida_bt.backends.fake.script import CALLS

    return ";".join(f"{call}=hang" for call in CALLS) if hang == "all" else f"{hang}=hang"


def _frida_tree(args: argparse.Namespace, params: dict[str, Any]) -> tuple[Any, py_trees.trees.BehaviourTree, str]:
    """Load the tree and bring it to its steady RUNNING state (falling back to hanging every call).

    Returns the root, the tree and the hang mode that made it steady."""
    for hang in dict.fromkeys((args.hang, "all")):
        py_trees.blackboard.Blackboard.clear()
        root, tree = _steady_frida(args, params, hang)
        if root.status is Status.RUNNING:
            return root, tree, hang
    raise RuntimeError(f"{args.tree} is {root.status.value} after warm-up; the bench needs a RUNNING tree")


def _steady_frida(args: argparse.Namespace, params: dict[str, Any],
                  hang: str) -> tuple[Any, py_trees.trees.BehaviourTree]:
    """One more copy of the frida tree (its own run namespace), set up on the fakes and warmed up."""
    from frida_bt.backends import make_backends
    from frida_bt.runtime import load_tree

    root = load_tree(args.tree, **params)
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup(**make_backends("fake", seed=0, inject=_script(hang)))
    for _ in range(args.warmup):
        tree.tick()
    return root, tree


def _steady(tree: py_trees.trees.BehaviourTree, warmup: int) -> _Counter:
    counter = _Counter()
    tree.add_visitor(counter)
    for _ in range(warmup):
        tree.tick()
    tree.visitors.remove(counter)
    return counter


def _block(tree: py_trees.trees.BehaviourTree, ticks: int) -> float:
    t0 = time.perf_counter()
    for _ in range(ticks):
        tree.tick()
    return (time.perf_counter() - t0) / ticks * 1e6


def _pct(values: list[float], q: float) -> float:
    return statistics.quantiles(values, n=100, method="inclusive")[int(q) - 1] if len(values) > 1 else values[0]


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Measure both trees; return the JSON line."""
    from frida_bt import trees

    params = trees.parse_cli_params(trees.load_spec(args.tree), args.params)
    root, frida, hang = _frida_tree(args, params)
    steady = _steady(frida, 1)
    plain = py_trees.trees.BehaviourTree(mirror(root, steady.seen))
    plain.setup()
    plain_steady = _steady(plain, args.warmup)
    fr: list[float] = []
    pt: list[float] = []
    for _ in range(args.blocks):
        fr.append(_block(frida, args.ticks))
        pt.append(_block(plain, args.ticks))
    f_med, p_med = statistics.median(fr), statistics.median(pt)
    line: dict[str, Any] = {
        "bench": "tick", "tree": str(args.tree), "nodes": len(list(root.iterate())),
        "py_trees_nodes": len(list(plain.root.iterate())),
        "depth": _depth(root), "py_trees_depth": _depth(plain.root),
        "visited_per_tick": len(steady.seen), "py_trees_visited_per_tick": len(plain_steady.seen),
        "n": args.blocks * args.ticks, "blocks": args.blocks,
        "frida_us_per_tick": round(f_med, 3), "py_trees_us_per_tick": round(p_med, 3),
        "frida_p95_us": round(_pct(fr, 95), 3), "py_trees_p95_us": round(_pct(pt, 95), 3),
        "ratio": round(f_med / p_med, 4), "target_ratio": 1.05,
        # each frida block over the py_trees block ticked right after it: less moved by load that
        # changes between the blocks than the ratio of the two medians
        "paired_ratio": round(statistics.median(f / p for f, p in zip(fr, pt)), 4),
        "latency": {"frida": histogram(fr, "us"), "py_trees": histogram(pt, "us")},
    }
    if args.breakdown:
        from frida_bt.bench import _tick_breakdown

        copies, counts, traced = _tick_breakdown.copies_without(lambda: _steady_frida(args, params, hang), root,
                                                                 steady.seen)
        line["breakdown"] = _tick_breakdown.measure(frida, plain, copies, counts, args.blocks, args.ticks, traced)
    return line
