"""Ready-made Jobs for backends.

* :class:`ComputeJob` runs a function on its first poll: the sim finishes
  compute work (perception, grasps, planning) that way, deterministically.
* :class:`StepJob` is polled once per tick and asks a ``step()`` function
  whether it is done: the shape of execution on the sim clock.
* :class:`WaitJob` succeeds once time has passed on a clock.
* :class:`ChainJob` runs the Jobs of several steps one after the other, so a
  leaf (pour: tilt, hold, upright) or a wrapper still hands out one Job.
* :func:`done` and :func:`failed` wrap a known outcome.

A :class:`BackendError` raised in ``poll()`` becomes the Job's failure (a
typed fault the tree may recover from); any other exception is a bug and
leaves ``poll()``, so no recovery branch retries it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Generic, TypeVar

from frida_bt.backends.base import Job, JobStatus
from frida_bt.clock import Clock
from frida_bt.errors import BackendError
from frida_bt.types import Code, Failure, FailureKind

T = TypeVar("T")

_UNSET: Any = object()


class JobBase(Generic[T]):
    """State machine shared by the Jobs here; subclasses implement ``_advance``."""

    def __init__(self, name: str, on_cancel: Callable[[], None] | None = None) -> None:
        self.name = name
        self._status = JobStatus.RUNNING
        self._value: T = _UNSET
        self._failure: Failure | None = None
        self._on_cancel = on_cancel

    def poll(self) -> JobStatus:
        """Advance once if still running, then return the status."""
        if self._status is JobStatus.RUNNING:
            try:
                self._advance()
            except BackendError as e:  # a typed fault; anything else is a bug and raises
                self._fail(e.failure)
        return self._status

    def result(self) -> T:
        """Return the value of a SUCCEEDED job."""
        if self._status is not JobStatus.SUCCEEDED:
            raise RuntimeError(f"job '{self.name}' has no result: {self._status.value}")
        return self._value

    @property
    def failure(self) -> Failure | None:
        """The failure of a FAILED or CANCELED job."""
        return self._failure

    def cancel(self) -> None:
        """Cancel a running job; the backend's cancel hook runs once."""
        if self._status is not JobStatus.RUNNING:
            return
        self._status = JobStatus.CANCELED
        self._failure = Failure(FailureKind.CANCELED, Code.CANCELED, f"{self.name} canceled")
        if self._on_cancel is not None:
            self._on_cancel()

    def _succeed(self, value: T) -> None:
        self._value = value
        self._status = JobStatus.SUCCEEDED

    def _fail(self, failure: Failure) -> None:
        self._failure = failure
        self._status = JobStatus.FAILED

    def _advance(self) -> None:
        raise NotImplementedError


class ComputeJob(JobBase[T]):
    """Runs ``fn()`` on the first poll and succeeds with its value."""

    def __init__(self, name: str, fn: Callable[[], T]) -> None:
        super().__init__(name)
        self._fn = fn

    def _advance(self) -> None:
        self._succeed(self._fn())


class StepJob(JobBase[T]):
    """Calls ``step()`` on every poll until it returns something other than ``StepJob.PENDING``."""

    PENDING: Any = object()

    def __init__(self, name: str, step: Callable[[], Any], on_cancel: Callable[[], None] | None = None) -> None:
        super().__init__(name, on_cancel)
        self._step = step

    def _advance(self) -> None:
        value = self._step()
        if value is not StepJob.PENDING:
            self._succeed(value)


class WaitJob(JobBase[None]):
    """Succeeds once ``seconds`` have passed on ``clock`` since it was made."""

    def __init__(self, name: str, clock: Clock, seconds: float) -> None:
        super().__init__(name)
        self._clock = clock
        self._until = clock.now() + seconds

    def _advance(self) -> None:
        if self._clock.now() >= self._until - 1e-9:
            self._succeed(None)


class ChainJob(JobBase[Any]):
    """Runs the Jobs that ``steps`` start, one after the other; fails with the first failure.

    A step is started only when the previous one has succeeded, so a step may
    read state (e.g. the arm's joints) that the previous one produced.  The
    chain's value is the last step's value; cancel cancels the running step.
    """

    def __init__(self, name: str, steps: Sequence[Callable[[], Job[Any]]]) -> None:
        super().__init__(name, on_cancel=self._cancel_current)
        self._steps = list(steps)
        self._current: Job[Any] | None = None
        self._last: Any = None

    def _advance(self) -> None:
        while True:
            if self._current is None:
                if not self._steps:
                    self._succeed(self._last)
                    return
                self._current = self._steps.pop(0)()
            status = self._current.poll()
            if status is JobStatus.RUNNING:
                return
            if status is not JobStatus.SUCCEEDED:
                self._fail(self._current.failure or Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, "step failed"))
                return
            self._last, self._current = self._current.result(), None

    def _cancel_current(self) -> None:
        self._steps.clear()
        if self._current is not None:
            self._current.cancel()


class _Known(JobBase[T]):
    def __init__(self, name: str, value: T = _UNSET, failure: Failure | None = None) -> None:
        super().__init__(name)
        if failure is not None:
            self._fail(failure)
        else:
            self._succeed(value)

    def _advance(self) -> None:  # pragma: no cover - never running
        pass


def done(name: str, value: T) -> JobBase[T]:
    """Return a job that has already succeeded with ``value``."""
    return _Known(name, value)


def failed(name: str, kind: FailureKind, code: str, message: str) -> JobBase[Any]:
    """Return a job that has already failed."""
    return _Known(name, failure=Failure(kind, code, message))
