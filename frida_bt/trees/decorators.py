"""Frida's own decorators, where py_trees' do not fit.

* :class:`ClockTimeout`: py_trees' Timeout reads ``time.monotonic``; ours
  reads the clock the runtime passes to ``setup(clock=...)`` (sim time), so
  timeouts are deterministic and faster than real time.
* :class:`TryEach`: walk ranked candidates from a blackboard tuple until the
  child succeeds, with a maximum count and a time budget (py_trees' ForEach
  has neither).
* :class:`Guard`: tick a condition every tick before the child; while it
  fails the child is stopped and the guard fails.

Each records its failures under the run's ``last_failure`` like a leaf does.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import py_trees
from py_trees.common import Status

from frida_bt.behaviours.base import node_path
from frida_bt.blackboard.access import PortAccess
from frida_bt.blackboard.keys import LAST_FAILURE, Key
from frida_bt.clock import Clock, WallClock
from frida_bt.types import Code, Failure, FailureKind

_RECORD = "_last_failure"


class _Records:
    """Mixin: record a Failure under ``last_failure`` and keep the clock from setup()."""

    ports: PortAccess
    clock: Clock
    failure: Failure | None

    def _init_records(self, name: str, namespace: str, reads: dict[str, tuple[str, Key[Any]]] | None = None,
                      writes: dict[str, tuple[str, Key[Any]]] | None = None) -> None:
        self.namespace = namespace
        record = {_RECORD: (LAST_FAILURE.name, LAST_FAILURE)}
        self.ports = PortAccess(name, namespace, reads or {}, {**(writes or {}), **record})
        self.clock = WallClock()
        self.failure = None

    def setup(self, **kwargs: Any) -> None:
        """Take the runtime's clock (``clock=``); other kwargs are for the leaves."""
        self.clock = kwargs.get("clock") or self.clock

    def record(self, failure: Failure) -> Status:
        """Record ``failure`` against this node and return FAILURE."""
        self.failure = failure.at(node_path(self))  # type: ignore[arg-type]  # a mixin of py_trees decorators: self is a Behaviour
        self.feedback_message = f"{failure.code}: {failure.message}"
        self.ports.set(_RECORD, self.failure)
        return Status.FAILURE

    def stored_failure(self) -> Failure | None:
        """Return the run's current ``last_failure`` (None when unset)."""
        value = self.ports.current(_RECORD)
        return value if isinstance(value, Failure) else None


class ClockTimeout(_Records, py_trees.decorators.Decorator):
    """Fail with TIMEOUT when the child runs longer than ``seconds`` on the injected clock."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, seconds: float, *, namespace: str) -> None:
        """``seconds`` of runtime clock from the child's start, then stop it and fail."""
        super().__init__(name=name, child=child)
        self.seconds = seconds
        self._deadline = 0.0
        self._init_records(name, namespace)

    def initialise(self) -> None:
        """Start the countdown."""
        self._deadline = self.clock.now() + self.seconds

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Fail before ticking the child again once the deadline has passed."""
        if self.status != Status.RUNNING:
            self.initialise()
        elif self.clock.now() >= self._deadline:
            self.stop(self._expire())
            yield self
            return
        yield from self.decorated.tick()
        status = self.update()
        if status != Status.RUNNING:
            self.stop(status)
        self.status = status
        yield self

    def update(self) -> Status:
        """Pass the child's result through; fail when it is still running past the deadline."""
        status = self.decorated.status
        if status == Status.RUNNING and self.clock.now() >= self._deadline:
            return self._expire()
        return status

    def _expire(self) -> Status:
        return self.record(Failure(FailureKind.TIMEOUT, Code.TIMEOUT,
                                   f"'{self.decorated.name}' still running after {self.seconds:g} s"))


class TryEach(_Records, py_trees.decorators.Decorator):
    """Run the child once per candidate (best first) until it succeeds."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, *, namespace: str,
                 candidates: tuple[str, Key[Any]], item: tuple[str, Key[Any]], max_tries: int | None = None,
                 budget: float | None = None, exhausted_code: str = Code.CANDIDATES_EXHAUSTED) -> None:
        """``candidates``/``item``: (key name, Key) read from and written to under ``namespace``."""
        super().__init__(name=name, child=child)
        self._init_records(name, namespace, reads={"candidates": candidates}, writes={"item": item})
        self.max_tries, self.budget, self.exhausted_code = max_tries, budget, exhausted_code
        self._items: tuple[Any, ...] = ()
        self._index = 0
        self._started = 0
        self._start = 0.0
        self._early: Failure | None = None

    def initialise(self) -> None:
        """Read the candidates and offer the first one."""
        self.failure, self._early, self._index, self._items, self._started = None, None, 0, (), 0
        self._start = self.clock.now()
        try:
            items = self.ports.get("candidates")
        except LookupError as e:
            self._early = Failure(FailureKind.PRECONDITION, Code.MISSING_INPUT, str(e))
            return
        if not isinstance(items, (tuple, list)):
            self._early = Failure(FailureKind.PRECONDITION, Code.MISSING_INPUT,
                                  f"candidates in '{self.ports.key_of('candidates')}' are not a tuple")
            return
        self._items = tuple(items)
        if not self._items:
            self._early = Failure(FailureKind.PRECONDITION, self.exhausted_code, "no candidates to try")
            return
        self._offer()

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Tick the child unless the candidates are unusable or the budget is spent."""
        if self.status != Status.RUNNING:
            self.initialise()
        elif self._over_budget():
            self.stop(self._budget_spent())
            yield self
            return
        if self._early is None:
            if self.decorated.status != Status.RUNNING:
                self._started += 1
            yield from self.decorated.tick()
        status = self.update()
        if status != Status.RUNNING:
            self.stop(status)
        self.status = status
        yield self

    def update(self) -> Status:
        """Succeed on the child's success; on its failure move to the next candidate, if any is left."""
        if self._early is not None:
            return self.record(self._early)
        status = self.decorated.status
        if status == Status.SUCCESS:
            self.feedback_message = f"candidate {self._index + 1} of {len(self._items)} succeeded"
            return Status.SUCCESS
        if status != Status.FAILURE:
            return self._budget_spent() if self._over_budget() else Status.RUNNING
        tried = self._index + 1
        if tried >= len(self._items) or (self.max_tries is not None and tried >= self.max_tries):
            last = self.stored_failure()
            why = f"; last: {last.code}: {last.message}" if last is not None else ""
            kind = last.kind if last is not None else FailureKind.EXECUTION
            message = f"{tried} of {len(self._items)} candidates failed{why}"
            return self.record(Failure(kind, self.exhausted_code, message))
        if self._over_budget():
            return self._budget_spent()
        self._index += 1
        problem = self._offer()
        return Status.RUNNING if problem is None else self.record(problem)

    def _offer(self) -> Failure | None:
        try:
            self.ports.set("item", self._items[self._index])
        except TypeError as e:  # a candidate of the wrong type: a failure of the run, not an exception out of tick()
            self._early = Failure(FailureKind.PRECONDITION, Code.MISSING_INPUT, str(e))
            return self._early
        self.feedback_message = f"trying candidate {self._index + 1} of {len(self._items)}"
        return None

    def _over_budget(self) -> bool:
        return self.budget is not None and self.clock.now() - self._start >= self.budget

    def _budget_spent(self) -> Status:
        return self.record(Failure(FailureKind.TIMEOUT, Code.TIMEOUT,
                                   f"budget of {self.budget:g} s spent after {self._started} of "
                                   f"{len(self._items)} candidates"))


class Guard(_Records, py_trees.composites.Composite):
    """Tick ``when`` every tick first; run ``child`` only while ``when`` succeeds.

    Like a reactive sequence of (when, child), except that while ``when`` is RUNNING the child
    waits (it is not stopped), and a failing ``when`` that recorded no failure records GUARD_FAILED.
    """

    def __init__(self, name: str, when: py_trees.behaviour.Behaviour, child: py_trees.behaviour.Behaviour, *,
                 namespace: str) -> None:
        """``when`` is a condition subtree; ``child`` is what it guards."""
        super().__init__(name, [when, child])
        self.when, self.child = when, child
        self._init_records(name, namespace)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Check the condition, then tick (or stop) the child."""
        if self.status != Status.RUNNING:
            self.initialise()
        before = self.stored_failure()
        yield from self.when.tick()
        status = self.when.status
        if status == Status.SUCCESS:
            self.current_child = self.child
            yield from self.child.tick()
            status = self.child.status
        elif status == Status.FAILURE:
            if self.child.status == Status.RUNNING:
                self.child.stop(Status.INVALID)
            if self.stored_failure() is before:
                self.record(Failure(FailureKind.PRECONDITION, Code.GUARD_FAILED,
                                    f"guard condition '{self.when.name}' failed"))
        if status != Status.RUNNING:
            self.stop(status)
        self.status = status
        yield self
