"""A run's chain of failures and the one that caused the run to fail.

Every failure a node records (a leaf's, or a decorator's such as a guard's or
a budget's) is kept in order.  A failure is *recovered* when a node above it
(below the tree's top node) later succeeds: a retry that worked, a selector
that found another way.  The run's cause is the first failure that was not
recovered: in a pick whose every move fails, the first move (not the move to
nav_pose of its failure branch, which ran last); in a lift that collides, the
COLLISION (not the guard or the postcondition that saw its consequences).
"""

from __future__ import annotations

from dataclasses import dataclass

import py_trees
from py_trees.common import Status

from frida_bt.types import Code, Failure


@dataclass(frozen=True)
class Recorded:
    """One failure of the run, in order, with whether a node above it later succeeded."""

    failure: Failure
    recovered: bool


class FailureChain(py_trees.visitors.VisitorBase):
    """Visitor: note each node's fresh failure and each node's success, in tick order."""

    def __init__(self) -> None:
        super().__init__(full=False)
        self._order = 0
        self._failures: list[tuple[int, Failure]] = []
        self._last_seen: dict[int, Failure] = {}
        self._succeeded: dict[str, int] = {}
        """Node path -> the order number of its last SUCCESS."""
        self._paths: dict[int, str] = {}

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        """Record ``behaviour``'s status as it is ticked."""
        self._order += 1
        if behaviour.status is Status.SUCCESS:
            self._succeeded[self._path(behaviour)] = self._order
        elif behaviour.status is Status.FAILURE:
            failure = getattr(behaviour, "failure", None)
            # A node keeps its Failure object until it fails again: record each object once.
            if isinstance(failure, Failure) and self._last_seen.get(id(behaviour)) is not failure:
                self._last_seen[id(behaviour)] = failure
                self._failures.append((self._order, failure))

    def chain(self) -> list[Recorded]:
        """Every failure of the run, in order."""
        return [Recorded(f, self._recovered(order, f.node)) for order, f in self._failures]

    def cause(self) -> Failure | None:
        """The first failure that no node above it recovered from, else the last failure.

        A guard whose condition declined without a reason of its own (GUARD_FAILED: this branch
        does not apply, e.g. 'not cutlery') is a choice, and the cause only when nothing else failed.
        """
        chain = self.chain()
        for choices_too in (False, True):
            for rec in chain:
                if not rec.recovered and (choices_too or rec.failure.code != Code.GUARD_FAILED):
                    return rec.failure
        return chain[-1].failure if chain else None

    def _recovered(self, order: int, node: str) -> bool:
        parts = node.split("/")
        # Ancestors below the tree's top node: the top node itself ends the run, it recovers nothing.
        for depth in range(len(parts) - 1, 1, -1):
            if self._succeeded.get("/".join(parts[:depth]), -1) > order:
                return True
        return False

    def _path(self, behaviour: py_trees.behaviour.Behaviour) -> str:
        path = self._paths.get(id(behaviour))
        if path is None:
            from frida_bt.behaviours.base import node_path

            path = self._paths[id(behaviour)] = node_path(behaviour)
        return path
