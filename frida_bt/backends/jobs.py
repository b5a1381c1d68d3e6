"""Ready-made Jobs for backends.

* :class:`ComputeJob` runs a function in the process's compute worker
  (:data:`COMPUTE`): its first poll starts it, later polls look whether it has
  finished, so compute work (perception, grasps, planning) never blocks a tick.
* :class:`StepJob` is polled once per tick and asks a ``step()`` function
  whether it is done: the shape of execution on the sim clock.
* :class:`WaitJob` succeeds once time has passed on a clock.
* :class:`ChainJob` runs the Jobs of several steps one after the other, so a
  leaf (pour: tilt, hold, upright) or a wrapper still hands out one Job.
* :func:`done` and :func:`failed` wrap a known outcome.
* :class:`JobSpy` wraps a backend and keeps every Job its calls hand out, so a
  bench or a test can find one left running after a run.

A :class:`BackendError` raised in ``poll()`` becomes the Job's failure (a
typed fault the tree may recover from); any other exception is a bug and
leaves ``poll()``, so no recovery branch retries it.
"""

from __future__ import annotations

import threading
import time
import weakref
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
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


class ComputeWorker:
    """The one thread that runs every :class:`ComputeJob` of a process, in the order they start.

    A thread, not a process: a thread shares the backends' models without copying
    them, and the paths that need them release the GIL often enough that a host's
    tick thread keeps its rate while they run (coal in C; OMPL calls its Python
    validity checker per state, and every callback lets a waiting thread in).
    What keeps the GIL for long and needs no live model (camera renders, the grasp
    search) the worker hands on to the compute child (``backends.child_process``).
    One thread, not a pool, so that compute Jobs never run concurrently with each other: they share state that is not thread-safe
    (pinocchio's model data, the collision checker's coal model, each backend's
    generator), and their order, hence every draw from those generators, is the
    order the tree started them, whatever the machine's speed.

    ``holding()`` is the sim's physics rule: physics does not step from the
    moment a compute Job starts until the tick that polls its result (or
    cancels it and its function has returned), so a compute Job takes no sim
    time and a run's trace is the same however long the computation took.
    """

    def __init__(self) -> None:
        self._pool: ThreadPoolExecutor | None = None
        self._lock = threading.Lock()
        # weak: a job dropped unpolled (a test, a host that discards a subtree) must not hold physics forever
        self._open: weakref.WeakSet[ComputeJob[Any]] = weakref.WeakSet()
        self._running: set[Future[Any]] = set()
        self._here = threading.local()
        self.started = 0
        """Functions submitted so far; the n-th has index n in ``spent_ms``."""
        self.spent_ms: list[float] = []
        """Wall milliseconds each submitted function took (0 until it returns): the runtime's phases."""
        self.names: list[str] = []
        """The name of the Job each submitted function is for (what a bench says was computing)."""

    def submit(self, job: ComputeJob[Any], fn: Callable[[], Any]) -> Future[Any]:
        """Queue ``fn`` for ``job``; physics is held until the job is released."""
        with self._lock:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="frida-compute")
            index = self.started
            self.started += 1
            self.spent_ms.append(0.0)
            self.names.append(job.name)

            def timed() -> Any:
                t0 = time.perf_counter()
                self._here.running = True
                try:
                    return fn()
                finally:
                    self._here.running = False
                    self.spent_ms[index] = (time.perf_counter() - t0) * 1e3

            future = self._pool.submit(timed)
            self._open.add(job)
            self._running.add(future)
        future.add_done_callback(self._finished)
        return future

    def release(self, job: ComputeJob[Any]) -> None:
        """The tree has seen ``job``'s outcome (or cancelled it): it no longer holds physics."""
        with self._lock:
            self._open.discard(job)

    def holding(self) -> bool:
        """True while a started compute Job's outcome is unseen or its function still runs."""
        with self._lock:
            return bool(self._open or self._running)

    def running_here(self) -> bool:
        """True in the worker thread while it runs a compute Job's function."""
        return bool(getattr(self._here, "running", False))

    def busy(self) -> bool:
        """True while a queued function has not returned (it may be reading backend state)."""
        with self._lock:
            return bool(self._running)

    def wait(self, timeout: float | None = None) -> bool:
        """Wait (wall time) until every queued function has returned; False on timeout."""
        with self._lock:
            pending = list(self._running)
        deadline = None if timeout is None else time.perf_counter() + timeout
        for future in pending:  # one deadline for all: ``timeout`` bounds the whole wait
            try:
                future.exception(None if deadline is None else max(0.0, deadline - time.perf_counter()))
            except TimeoutError:
                return False
            self._finished(future)  # done callbacks may run after the waiters wake: do not count it as running
        return True

    def _finished(self, future: Future[Any]) -> None:
        with self._lock:
            self._running.discard(future)


COMPUTE = ComputeWorker()
"""The process's compute worker (``ComputeJob``'s default)."""


class ComputeJob(JobBase[T]):
    """Runs ``fn()`` in the compute worker and succeeds with its value.

    The first poll starts it: ``snapshot()``, if given, runs there, on the
    polling (tick) thread, and ``fn`` receives its value.  A function that needs
    state the tick thread also changes (the arm's joints, the scene) reads it
    in ``snapshot`` so that the worker never sees it half-changed.  Later polls
    only look whether ``fn`` has returned; its value (or exception, handled as
    ``poll`` handles any) is taken on the first poll after it returned, never on
    the poll that started it, so the number of ticks a Job takes does not
    depend on the machine's speed.  Cancelling drops the outcome; the function
    runs to its end (it cannot be interrupted) and holds physics till then.
    """

    def __init__(self, name: str, fn: Callable[..., T], *, snapshot: Callable[[], Any] | None = None,
                 worker: ComputeWorker | None = None) -> None:
        super().__init__(name)
        self._fn, self._snapshot = fn, snapshot
        self._worker = worker if worker is not None else COMPUTE
        self._future: Future[T] | None = None

    def _advance(self) -> None:
        if self._future is None:
            if self._snapshot is None:
                self._future = self._worker.submit(self, self._fn)
            else:
                taken = self._snapshot()
                self._future = self._worker.submit(self, lambda: self._fn(taken))
            return
        if not self._future.done():
            return
        self._release()
        self._succeed(self._future.result())

    def cancel(self) -> None:
        """Cancel: the outcome is dropped and the job no longer holds physics once its function returns."""
        super().cancel()
        self._worker.release(self)

    def _release(self) -> None:
        self._worker.release(self)


def poll_settled(job: Job[Any], worker: ComputeWorker | None = None) -> JobStatus:
    """Poll ``job``; if that left compute running, wait for it and poll again (for synchronous callers).

    A script or test without a tick loop calls this where it would call ``poll()``: a compute
    Job then finishes in one call, and a move has its plan and has started executing.
    """
    status = job.poll()
    w = worker if worker is not None else COMPUTE
    if status is JobStatus.RUNNING and w.holding():
        w.wait()
        status = job.poll()
    return status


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


class JobSpy:
    """Forwards to a backend and keeps, in ``jobs``, every Job its calls hand out (to find one left running).

    ``wrap`` replaces each Job before it is kept and handed on (a test's wrapper that counts cancels).
    """

    def __init__(self, backend: Any, jobs: list[Any], wrap: Callable[[Any], Any] | None = None) -> None:
        self._backend, self._jobs, self._wrap = backend, jobs, wrap

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._backend, name)
        if not callable(attr):
            return attr

        def call(*args: Any, **kwargs: Any) -> Any:
            out = attr(*args, **kwargs)
            if hasattr(out, "poll") and hasattr(out, "cancel"):
                if self._wrap is not None:
                    out = self._wrap(out)
                self._jobs.append(out)
            return out

        return call
