"""Jobs that leaves compose from backend Jobs: a clock wait and a chain of steps.

They keep the backend contract (poll never raises, cancel is idempotent) so a
leaf that chains several backend calls (pour: tilt, hold, upright; a scan:
move, look, move, look) still starts exactly one Job and polls it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from frida_bt.backends.base import Job, JobStatus
from frida_bt.clock import Clock
from frida_bt.errors import BackendError
from frida_bt.types import Code, Failure, FailureKind


class _LocalJob:
    """The status bookkeeping shared by the jobs below."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._status = JobStatus.RUNNING
        self._value: Any = None
        self._failure: Failure | None = None

    @property
    def failure(self) -> Failure | None:
        """The failure of a FAILED or CANCELED job."""
        return self._failure

    def result(self) -> Any:
        """Return the value of a SUCCEEDED job."""
        if self._status is not JobStatus.SUCCEEDED:
            raise RuntimeError(f"job '{self.name}' has no result: {self._status.value}")
        return self._value

    def _stop(self, status: JobStatus, failure: Failure | None = None) -> JobStatus:
        self._status, self._failure = status, failure
        return status


class WaitJob(_LocalJob):
    """Succeeds once ``seconds`` have passed on ``clock`` since it was made."""

    def __init__(self, name: str, clock: Clock, seconds: float) -> None:
        super().__init__(name)
        self._clock = clock
        self._until = clock.now() + seconds

    def poll(self) -> JobStatus:
        """Return SUCCEEDED once the clock has reached the deadline."""
        if self._status is JobStatus.RUNNING and self._clock.now() >= self._until - 1e-9:
            return self._stop(JobStatus.SUCCEEDED)
        return self._status

    def cancel(self) -> None:
        """Stop waiting."""
        if self._status is JobStatus.RUNNING:
            self._stop(JobStatus.CANCELED, Failure(FailureKind.CANCELED, Code.CANCELED, f"{self.name} canceled"))


Step = Callable[[], Job[Any]]


class ChainJob(_LocalJob):
    """Runs the Jobs that ``steps`` start, one after the other; fails with the first failure.

    A step is started only when the previous one has succeeded, so a step may
    read state (e.g. the arm's joints) that the previous one produced.  The
    chain's value is the last step's value.
    """

    def __init__(self, name: str, steps: Sequence[Step]) -> None:
        super().__init__(name)
        self._steps = list(steps)
        self._current: Job[Any] | None = None

    def poll(self) -> JobStatus:
        """Advance the current step; start the next one when it succeeds."""
        while self._status is JobStatus.RUNNING:
            if self._current is None:
                if not self._steps:
                    return self._stop(JobStatus.SUCCEEDED)
                try:
                    self._current = self._steps.pop(0)()
                except BackendError as e:
                    return self._stop(JobStatus.FAILED, e.failure)
                except Exception as e:  # noqa: BLE001 - a fault fails the job, never the tree
                    failure = Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"{type(e).__name__}: {e}")
                    return self._stop(JobStatus.FAILED, failure)
            status = self._current.poll()
            if status is JobStatus.RUNNING:
                return status
            if status is not JobStatus.SUCCEEDED:
                failure = self._current.failure or Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, "step failed")
                return self._stop(JobStatus.FAILED, failure)
            self._value = self._current.result()
            self._current = None
        return self._status

    def cancel(self) -> None:
        """Cancel the running step and drop the rest; idempotent."""
        if self._status is not JobStatus.RUNNING:
            return
        self._steps.clear()
        if self._current is not None:
            self._current.cancel()
        self._stop(JobStatus.CANCELED, Failure(FailureKind.CANCELED, Code.CANCELED, f"{self.name} canceled"))
