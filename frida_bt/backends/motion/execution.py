"""Execution glue: a move's Job (plan in the compute worker, then follow the driver) and a fallback clock."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from frida_bt.backends.base import ArmDriver, Job, JobStatus
from frida_bt.backends.jobs import ComputeJob, StepJob
from frida_bt.errors import BackendError
from frida_bt.types import Code, FailureKind, Trajectory


class MoveJob:
    """Plan in the compute worker (from a snapshot taken on the first poll), then follow the driver's execution job.

    ``snapshot`` runs on the tick thread when the job starts (the measured joints:
    the driver is the tick thread's); ``plan(snapshot)`` runs in the worker.
    """

    def __init__(self, name: str, plan: Callable[[Any], Trajectory], driver: ArmDriver,
                 snapshot: Callable[[], Any]) -> None:
        self._driver = driver
        self._planning: ComputeJob[Trajectory] = ComputeJob(f"{name} (plan)", plan, snapshot=snapshot)
        self._trajectory: Trajectory | None = None
        self._exec: Job[None] | None = None
        self.job: StepJob[Trajectory] = StepJob(name, self._step, on_cancel=self._cancel)

    def _step(self) -> object:
        if self._trajectory is None:
            status = self._planning.poll()
            if status is JobStatus.RUNNING:
                return StepJob.PENDING
            if status is not JobStatus.SUCCEEDED:
                f = self._planning.failure
                assert f is not None
                raise BackendError(f.kind, f.code, f.message)
            self._trajectory = self._planning.result()
            if len(self._trajectory.times) < 2:
                return self._trajectory  # already there
            self._exec = self._driver.execute(self._trajectory)
        assert self._exec is not None
        status = self._exec.poll()
        if status is JobStatus.SUCCEEDED:
            return self._trajectory
        if status is JobStatus.RUNNING:
            return StepJob.PENDING
        f = self._exec.failure
        kind = FailureKind.CANCELED if status is JobStatus.CANCELED else FailureKind.EXECUTION
        raise BackendError(kind, f.code if f else Code.BACKEND_ERROR, f.message if f else "execution failed")

    def _cancel(self) -> None:
        self._planning.cancel()
        if self._exec is not None:
            self._exec.cancel()
        self._driver.stop()


class TickClock:
    """Fallback time base: counts calls at an assumed 50 Hz tick (use the sim clock instead)."""

    def __init__(self, period: float = 0.02) -> None:
        self._calls, self._period = 0, period

    def now(self) -> float:
        self._calls += 1
        return self._calls * self._period
