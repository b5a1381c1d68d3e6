"""Where the tick bench's extra microseconds go: frida's tree with one kind of node swapped out.

For each kind of frida node on the steady path (the tree's root, action leaves, condition
leaves, and each of frida's own node types: guard, if, switch, try_each, ...) a fresh copy of
the steady frida tree has every node of that kind replaced, in place, by the py_trees built-in
the mirror uses for it (:func:`frida_bt.bench.tick.stand_in`), over the same children.  A kind's
share is what the swap saves: the root tick of the copy against frida's blocks on either side
of it, median over rounds, in microseconds per tick.  Only the root's tick is timed there, which
keeps the differences above the machine's noise; the rest of ``BehaviourTree.tick`` is py_trees
walking every node for its visitors, the same code on both trees, and its share (``tree_walk``) is
the whole tick's overhead, frida against the mirror between frida's blocks, less the root tick's.
``unattributed_us`` is what no swap accounts for in the root tick, and ``noise_floor_us`` the
share of a copy with nothing swapped.  ``trace_attached_us`` is apart: what a copy with a trace
attached (``--trace``, a recording) costs more per tick, its record of each tick included.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import py_trees
from py_trees.common import Status

from frida_bt.bench.tick import _block, _steady, stand_in
from frida_bt.behaviours.base import Action, Condition, Leaf
from frida_bt.trees.nodetypes import NODE_TYPES
from frida_bt.trees.root import TreeRoot


WALK = "tree_walk"
"""The rest of a tick: py_trees' walk of every node for its visitors, which costs more on frida's
tree (more classes, bigger nodes, spread through memory) only once the tick has run, never when timed alone."""
NOTHING = "nothing"
"""The control copy: nothing swapped, so its share is the measurement's noise."""


def kind(node: py_trees.behaviour.Behaviour) -> str | None:
    """The breakdown's name for ``node``'s kind; None for py_trees' own nodes (nothing to swap)."""
    if isinstance(node, TreeRoot):
        return "root"
    if isinstance(node, Action):
        return "action_leaves"
    if isinstance(node, Condition):
        return "condition_leaves"
    if isinstance(node, Leaf):
        return "other_leaves"
    if not type(node).__module__.startswith("frida_bt."):
        return None
    by_class = {cls: name for name, t in NODE_TYPES.items() for cls in t.classes}
    return by_class.get(type(node), type(node).__name__)


def kinds_on_path(root: py_trees.behaviour.Behaviour, seen: dict[int, Status]) -> dict[str, int]:
    """How many nodes of each frida kind a steady tick visits."""
    counts: dict[str, int] = {}
    for node in root.iterate():
        name = kind(node) if id(node) in seen else None
        if name is not None:
            counts[name] = counts.get(name, 0) + 1
    return counts


def without(tree: py_trees.trees.BehaviourTree, seen: dict[int, Status], name: str) -> None:
    """Swap every visited node of kind ``name`` in the steady ``tree`` for its py_trees stand-in."""
    for node in list(tree.root.iterate()):
        if id(node) in seen and kind(node) == name:
            _replace(tree, node, _running_stand_in(node, seen))


def _running_stand_in(node: py_trees.behaviour.Behaviour, seen: dict[int, Status]) -> py_trees.behaviour.Behaviour:
    """The stand-in over ``node``'s own children, in ``node``'s state (status, the child it is at)."""
    current = getattr(node, "_branch", None) or getattr(node, "current_child", None)  # an if keeps its branch apart
    kids = list(node.children)
    for child in kids:  # py_trees adopts only orphans
        child.parent = None
    new = stand_in(node, seen, kids)
    new.status = node.status
    if current is not None and current in new.children:
        new.current_child = current
    for child in new.children:
        child.parent = new
    return new


def _replace(tree: py_trees.trees.BehaviourTree, old: py_trees.behaviour.Behaviour,
             new: py_trees.behaviour.Behaviour) -> None:
    parent = old.parent
    if parent is None:
        tree.root = new
        return
    new.parent = parent
    parent.children[parent.children.index(old)] = new
    for attr, value in list(vars(parent).items()):  # decorated, current_child, an if's branch, a guard's child...
        if value is old:
            setattr(parent, attr, new)


def root_block(tree: py_trees.trees.BehaviourTree, ticks: int) -> float:
    """Microseconds per tick of the root's tick alone: the walk py_trees adds to every tick
    (``BehaviourTree.tick`` iterates the whole tree for its visitors) is the same code on both trees."""
    root = tree.root
    t0 = time.perf_counter()
    for _ in range(ticks):
        for _node in root.tick():
            pass
    return (time.perf_counter() - t0) / ticks * 1e6


class Traced:
    """A steady copy of the tree with a :class:`~frida_bt.trace.Trace` attached, as ``run(trace=...)`` does.

    py_trees' activity stream, which the trace reads the tick's blackboard writes from, is
    process-wide: it is on only while this copy ticks, so the other trees run as without a trace.
    The backends are not wrapped: a steady tick starts no call, it polls the one that hangs.
    """

    def __init__(self, root: py_trees.behaviour.Behaviour, tree: py_trees.trees.BehaviourTree) -> None:
        from frida_bt.trace import Trace

        self.tree, self.trace = tree, Trace(None, timings=False)
        board = py_trees.blackboard.Blackboard
        was = board.activity_stream
        self.trace.attach(tree, root, root.namespace)
        self._stream, board.activity_stream = board.activity_stream, was

    def block(self, ticks: int) -> float:
        """Microseconds per tick of ``ticks`` ticks, each followed by the trace's record of it."""
        board = py_trees.blackboard.Blackboard
        self.trace.records.clear()  # only this block's, kept until the next
        was, board.activity_stream = board.activity_stream, self._stream
        t0 = time.perf_counter()
        for i in range(ticks):
            self.tree.tick()
            self.trace.tick(i, 0.0)
        us = (time.perf_counter() - t0) / ticks * 1e6
        board.activity_stream = was
        return us


def measure(frida: py_trees.trees.BehaviourTree, plain: py_trees.trees.BehaviourTree,
            copies: dict[str, py_trees.trees.BehaviourTree], counts: dict[str, int],
            blocks: int, ticks: int, traced: Traced) -> dict[str, Any]:
    """The breakdown of the JSON line: each copy's root tick against frida's blocks on either side of it."""
    visits = len(_steady(frida, 1).seen)
    for name, copy in copies.items():  # a swap must keep the steady state: the same visits every tick
        if len(_steady(copy, 1).seen) != visits or copy.root.status is not Status.RUNNING:
            raise RuntimeError(f"swapping out {name} changed the steady tick; its share would not be overhead")
    others = {**copies, "py_trees": plain}
    saved: dict[str, list[float]] = {name: [] for name in others}
    full: list[float] = []
    trace: list[float] = []
    fr: list[float] = []
    pt: list[float] = []
    for _ in range(blocks):
        for name, tree in others.items():
            before, x, after = root_block(frida, ticks), root_block(tree, ticks), root_block(frida, ticks)
            saved[name].append((before + after) / 2 - x)
            fr += [before, after]
            if tree is plain:
                pt.append(x)
        before, x, after = _block(frida, ticks), _block(plain, ticks), _block(frida, ticks)
        full.append((before + after) / 2 - x)
        before, x, after = _block(frida, ticks), traced.block(ticks), _block(frida, ticks)
        trace.append(x - (before + after) / 2)
    shares = {name: round(statistics.median(saved[name]), 3) for name in counts}
    root_overhead = statistics.median(saved["py_trees"])
    overhead = statistics.median(full)
    shares[WALK] = round(overhead - root_overhead, 3)
    return {
        "method": "root tick of frida minus that of frida with one kind of node swapped for the mirror's "
                  "py_trees stand-in, frida measured on both sides; median over rounds, us per tick; "
                  f"{WALK}: the whole tick's overhead less the root tick's",
        "nodes_on_path": counts, "us_per_tick": shares,
        "overhead_us": round(overhead, 3), "root_tick_overhead_us": round(root_overhead, 3),
        "unattributed_us": round(root_overhead - sum(v for k, v in shares.items() if k != WALK), 3),
        "noise_floor_us": round(statistics.median(saved[NOTHING]), 3),
        # not in overhead_us: a py_trees tree has no trace, and a run attaches one only when asked
        "trace_attached_us": round(statistics.median(trace), 3),
        "frida_root_tick_us": round(statistics.median(fr), 3),
        "py_trees_root_tick_us": round(statistics.median(pt), 3),
        "blocks": blocks, "ticks": ticks,
    }


def copies_without(load: Any, root: py_trees.behaviour.Behaviour,
                   seen: dict[int, Status]) -> tuple[dict[str, py_trees.trees.BehaviourTree], dict[str, int], Traced]:
    """One steady copy of the tree per kind on the path (``load()`` builds one), with that kind swapped."""
    counts = kinds_on_path(root, seen)
    copies = {}
    for name in (NOTHING, *counts):
        _, tree = load()
        without(tree, _steady(tree, 1).seen, name)
        copies[name] = tree
    return copies, counts, Traced(*load())
