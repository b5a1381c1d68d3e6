"""``if``/``then``/``else``: tick the condition, then run one branch (BehaviorTree.CPP's IfThenElse).

The condition is ticked until it is no longer RUNNING, once per run of the node;
its success runs ``then``, its failure ``else`` (or fails the node when there is
no ``else``).  The branch is not re-checked while it runs: a condition that must
hold throughout is a ``guard``.  It replaces a ``guard`` followed by the same
condition under ``invert`` in a sibling, which wrote the condition twice.
"""

from __future__ import annotations

from typing import Any

from collections.abc import Iterator

import py_trees
from py_trees.common import Status

from frida_bt.trees.nodetypes.base import NODE_TYPES, Keys, NodeType, meet, tick_chosen


class IfThenElse(py_trees.composites.Composite):
    """``children`` are (condition, then) or (condition, then, else)."""

    def __init__(self, name: str, condition: py_trees.behaviour.Behaviour, then: py_trees.behaviour.Behaviour,
                 otherwise: py_trees.behaviour.Behaviour | None = None) -> None:
        """``otherwise`` None: a failing condition fails the node."""
        super().__init__(name, [condition, then] + ([otherwise] if otherwise is not None else []))
        self.condition, self.then, self.otherwise = condition, then, otherwise
        self._branch: py_trees.behaviour.Behaviour | None = None

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Settle the condition, then tick the chosen branch.

        Once the branch is chosen this returns the branch's tick instead of wrapping it in a
        generator of its own: every node ticked below yields through one layer fewer.
        """
        if self.status == Status.RUNNING and self._branch is not None:
            return tick_chosen(self, self._branch)
        return self._settle()

    def _settle(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status != Status.RUNNING:
            self._branch = None
            self.initialise()
        if self._branch is None:
            self.current_child = self.condition
            yield from self.condition.tick()
            decided = self.condition.status
            if decided == Status.RUNNING:
                self.status = Status.RUNNING
                yield self
                return
            self._branch = self.then if decided == Status.SUCCESS else self.otherwise
            if self._branch is None:
                self.stop(Status.FAILURE)
                yield self
                return
        yield from tick_chosen(self, self._branch)


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """``then`` starts from the condition's success set, ``else`` from its failure set."""
    cond_ok, cond_fail = analysis.run(p.children[0], s)
    then_ok, then_fail = analysis.run(p.children[1], cond_ok)
    if len(p.children) < 3:
        return then_ok, meet(then_fail, cond_fail)
    else_ok, else_fail = analysis.run(p.children[2], cond_fail)
    return meet(then_ok, else_ok), meet(then_fail, else_fail)


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """An IfThenElse of the built condition and branches."""
    return IfThenElse(p.name, *kids)


NODE_TYPES.add("if", NodeType(
    "if", "tick 'if' until it settles; its success runs 'then', its failure 'else' (or fails without one)",
    ("if", "then", "else"), flow, build, optional_slots=("else",), classes=(IfThenElse,)))
