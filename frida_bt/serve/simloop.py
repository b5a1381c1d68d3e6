"""The sim thread of ``serve sim``: one thread owns the world and its backends.

pybullet, the planners and the sim's Jobs are not thread-safe, and ROS
callbacks arrive on executor threads.  So every request is a :class:`Task`
handed to :class:`SimLoop`, whose single thread starts it, polls its Job and
steps physics, exactly as :func:`frida_bt.runtime.run` does in one process:
poll the running Jobs, then advance the world one control period.

**The stepping rule.**  ``/clock`` is the world's physics time:

* while a Task's Job is running (an arm motion, a gripper stroke, a descent,
  a flat-grasp average), the world steps as fast as it can (unpaced), so a pick
  served over ROS runs faster than real time, as it does in one process;
* between two requests of a client the world **holds still** for up to
  ``CLIENT_GRACE`` (10 s of wall time after the last request ended), so the
  time a client spends between its calls -- DDS round trips, its own ticks
  and compute, a loaded machine -- does not become physics: an object in the
  simulated fingers does not slowly pivot there because the machine is busy;
* once nothing has run for longer than that, the world steps at real time (the
  arm holds, objects rest), so an idle server costs little and a client's
  waits on sim time (a pour's hold) pass as they would on the robot;
* ``realtime=True`` paces every step to the wall clock (for watching).

**Compute waits for nobody and the world waits for compute.**  A Task's first
poll runs on this thread between two steps; a compute Job (perception, grasp
search, heatmap, planning) finishes inside that poll, so no sim time passes
while it computes -- the same as in one process, where compute Jobs finish in
one tick.  That keeps served results equal to in-process ones for the same
world state, and a slow machine changes wall time, not outcomes.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from frida_bt.backends.base import JobStatus
from frida_bt.backends.bundle import Backends
from frida_bt.serve.owner import BackendThread
from frida_bt.types import Code, Failure, FailureKind

log = logging.getLogger("frida_bt.serve.sim")

CLIENT_GRACE = 10.0
"""After a request ends, the world holds still this long for the client's next one, wall seconds.

1 s was too short: between a PICK and a PLACE goal ``serve manipulation`` builds the next run's
ros2 node, whose discovery took over 3 s on a loaded 2-core machine, and the bottle held at
nav_pose meanwhile tipped in the simulated fingers (the three-process test failed NOT_PLACED
under a busy core).  A client that waits on sim time loses nothing: its clock goes on at the
wall clock's rate once /clock is 2 s stale (backends/ros2/node.RosClock)."""
IDLE_RESYNC = 0.1
"""If paced stepping falls this far behind the wall clock, seconds, it restarts its reference."""


class Task:
    """A request for the sim thread: ``start()`` runs there and returns a Job (or a plain value)."""

    def __init__(self, name: str, start: Callable[[], Any]) -> None:
        self.name = name
        self._start = start
        self.job: Any = None
        self.status = JobStatus.RUNNING
        self.value: Any = None
        self.failure: Failure | None = None
        self.done = threading.Event()
        self._cancel = threading.Event()

    def cancel(self) -> None:
        """Ask the sim thread to cancel the Job (it stops the arm); safe from any thread."""
        self._cancel.set()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the Task ended; False on timeout."""
        return self.done.wait(timeout)

    @property
    def ok(self) -> bool:
        """Whether the Task succeeded."""
        return self.status is JobStatus.SUCCEEDED

    def _begin(self) -> None:
        try:
            started = self._start()
        except Exception as e:  # noqa: BLE001 - a fault in a request fails that request, not the server
            self._end(JobStatus.FAILED, failure=_fault(self.name, e))
            return
        if hasattr(started, "poll") and hasattr(started, "result"):
            self.job = started
        else:
            self._end(JobStatus.SUCCEEDED, value=started)

    def _advance(self) -> None:
        if self.done.is_set() or self.job is None:
            return
        if self._cancel.is_set():
            self.job.cancel()
        try:
            status = self.job.poll()
        except Exception as e:  # noqa: BLE001 - Jobs should not raise; a bad one fails its Task
            self._end(JobStatus.FAILED, failure=_fault(self.name, e))
            return
        if status is JobStatus.RUNNING:
            return
        if status is JobStatus.SUCCEEDED:
            self._end(status, value=self.job.result())
        else:
            self._end(status, failure=self.job.failure)

    def _end(self, status: JobStatus, value: Any = None, failure: Failure | None = None) -> None:
        self.status, self.value, self.failure = status, value, failure
        if status is not JobStatus.SUCCEEDED and failure is None:
            self.failure = Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"{self.name} ended {status.value}")
        self.done.set()


def _fault(name: str, e: Exception) -> Failure:
    failure = getattr(e, "failure", None)
    if isinstance(failure, Failure):
        return failure
    return Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"{name}: {type(e).__name__}: {e}")


@dataclass
class StepInfo:
    """What the loop tells its listener after a step (for /clock and /joint_states)."""

    now: float
    joints: tuple[float, ...]
    velocities: tuple[float, ...]
    efforts: tuple[float, ...]


class SimLoop(BackendThread):
    """Owns the sim backends on one thread; serves :class:`Task` requests between physics steps.

    Args:
        build: returns the sim bundle (``make_sim_backends``), called on the thread.
        realtime: pace every step to the wall clock.
        on_step: called on the thread after each step with a :class:`StepInfo` (publishers).
    """

    def __init__(self, build: Callable[[], Backends], *, realtime: bool = False,
                 on_step: Callable[[StepInfo], None] | None = None) -> None:
        super().__init__("sim", build)
        self.realtime = realtime
        self.on_step = on_step
        self._queue: queue.Queue[Task] = queue.Queue()
        self._active: list[Task] = []
        self._stop = threading.Event()
        self._anchor = (0.0, 0.0)
        self._last_active = -CLIENT_GRACE

    # ------------------------------------------------------------------ life

    def stop(self) -> None:
        """Cancel what runs, stop the arm, close the world and join the thread."""
        self._stop.set()
        self._thread.join(timeout=10.0)

    @property
    def world(self) -> Any:
        """The sim world (read it only from Tasks)."""
        return self.backends.world

    # ------------------------------------------------------------------ requests

    def submit(self, name: str, start: Callable[[], Any]) -> Task:
        """Queue a Task; ``start`` runs on the sim thread and returns a Job or a value."""
        task = Task(name, start)
        if self._stop.is_set():
            task._end(JobStatus.FAILED, failure=Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR,
                                                       "the sim server is stopping"))
            return task
        self._queue.put(task)
        return task

    def call(self, name: str, start: Callable[[], Any], timeout: float = 60.0) -> Task:
        """Submit and wait; a Task still running after ``timeout`` is canceled and reported TIMEOUT."""
        task = self.submit(name, start)
        if not task.wait(timeout):
            task.cancel()
            task.wait(5.0)
            if not task.done.is_set():
                task._end(JobStatus.FAILED, failure=Failure(FailureKind.TIMEOUT, Code.TIMEOUT,
                                                           f"{name}: no result within {timeout:g} s"))
        return task

    def stop_all(self) -> None:
        """On the thread: cancel every running Task (each stops what it moves) and hold the arm."""
        for task in self._active:
            task.cancel()
            task._advance()
        self._stop_arm()

    def reset(self, rebuild: Callable[[], Backends]) -> None:
        """On the thread: cancel every running Task, close the world and build anew (t = 0)."""
        self.stop_all()
        self._close()
        self.backends = rebuild()
        self._anchor = (time.perf_counter(), float(self.world.now))

    # ------------------------------------------------------------------ the thread

    def _built(self) -> None:
        self._anchor = (time.perf_counter(), float(self.world.now))

    def _serve(self) -> None:
        try:
            while not self._stop.is_set():
                self._cycle()
        finally:
            self.stop_all()
            self._close()

    def _cycle(self) -> None:
        self._take(self._wait_for())
        if self._active:
            for task in list(self._active):
                task._advance()
            self._active = [t for t in self._active if not t.done.is_set()]
            self._last_active = time.perf_counter()
        if not self._active and self._waiting_for_client():
            self._anchor = (time.perf_counter(), float(self.world.now))  # real time restarts from here
            if self.on_step is not None:
                self._notify()  # the state does not change, but a client may wait for the next message
            return
        try:
            self.world.step(self.world.control_period)
        except Exception:  # noqa: BLE001 - keep serving; the fault shows in the next requests
            log.exception("world.step failed")
        if self.on_step is not None:
            self._notify()
        if self.realtime or not self._active:
            self._pace()
        else:
            self._anchor = (time.perf_counter(), float(self.world.now))

    def _waiting_for_client(self) -> bool:
        """Whether the world holds still for a client's next call (within CLIENT_GRACE of the last Task)."""
        return not self._active and time.perf_counter() - self._last_active < CLIENT_GRACE

    def _wait_for(self) -> float:
        """How long to wait for a request before the next cycle, seconds (0 while a Task runs)."""
        if self._active:
            return 0.0
        if self._waiting_for_client():
            return min(self.world.control_period, CLIENT_GRACE - (time.perf_counter() - self._last_active))
        return max(0.0, self._ahead())

    def _take(self, timeout: float) -> None:
        """Start queued Tasks, waiting up to ``timeout`` seconds for the first."""
        while True:
            try:
                task = self._queue.get(timeout=timeout) if timeout > 0 else self._queue.get_nowait()
            except queue.Empty:
                return
            timeout = 0.0
            task._begin()
            if task.done.is_set():
                self._last_active = time.perf_counter()
            else:
                self._active.append(task)

    def _ahead(self) -> float:
        wall0, sim0 = self._anchor
        return (float(self.world.now) - sim0) - (time.perf_counter() - wall0)

    def _pace(self) -> None:
        ahead = self._ahead()
        if ahead < -IDLE_RESYNC:
            self._anchor = (time.perf_counter(), float(self.world.now))
        elif ahead > 0 and self.realtime:
            time.sleep(ahead)

    def _notify(self) -> None:
        arm = self.world.arm
        try:
            self.on_step(StepInfo(float(self.world.now), tuple(arm.joints()), tuple(arm.velocities()),
                                  tuple(arm.efforts())))
        except Exception:  # noqa: BLE001 - a publisher fault must not stop physics
            log.exception("step listener failed")

    def _stop_arm(self) -> None:
        if self.backends.has("motion"):
            try:
                self.backends.motion.stop()
            except Exception:  # noqa: BLE001
                log.exception("stopping the arm failed")

    def _close(self) -> None:
        self.backends.close()
