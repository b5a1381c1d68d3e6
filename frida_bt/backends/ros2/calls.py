"""A service call or an action goal across the wire, as a :class:`~frida_bt.backends.base.Job`.

Both Jobs are non-blocking state machines that the tick polls: they look at
futures the node's spin thread completes, and at the wall clock for their
deadlines.  Deadlines are wall time on purpose: they bound how long a tree
waits on a server, which is a property of the network and the server process,
not of the (maybe simulated) task.

Failures are typed, never a hang:

* the server is not discovered within ``deadlines.discovery`` ->
  ``BACKEND_UNAVAILABLE`` (nothing was sent); an endpoint this bundle has paid
  discovery for once (found, or found absent) is waited for only
  ``deadlines.recheck`` later: one that is gone from the graph has left, and
  a tree's failure path after a server died then ends in seconds;
* no answer (goal acceptance, result, response) within the call's deadline ->
  ``TIMEOUT`` (a goal is cancelled on the server first);
* a goal rejected -> ``GOAL_REJECTED``; aborted -> the failure its ``success``
  names (convert.MOTION_CODES);
* the server leaves the graph while the call is open -> ``SERVER_LOST``, after
  ``deadlines.lost_grace`` (a server that restarts its participant is not lost).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

from action_msgs.msg import GoalStatus

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import JobBase
from frida_bt.types import Code, Failure, FailureKind

T = TypeVar("T")

DISCOVERY_S = 10.0
"""A server not discovered within this is absent, seconds.  A fresh Context pays DDS discovery:
0.1-1 s on loopback on a quiet machine, over 3 s measured at load 15 on 2 cores; each endpoint pays
it once per bundle (clients are kept)."""
RECHECK_S = 1.0
"""An endpoint discovered before, or found absent before, is waited for this long on later calls,
seconds: after a server died, a tree's recovery branches (other grasps, remove objects, return to
nav_pose, five tries) then fail in seconds instead of paying the full discovery wait on each first
call to an endpoint (61 s to end a pick whose serve sim was killed, at load 16); a server that came
back meanwhile is used at once."""
QUICK_S = 10.0
"""Scene, gripper and detection calls, seconds: milliseconds of work on the server, so 10 s only
covers a slow machine (FRIDA waits 5 s for a service and 8 s for a flat grasp)."""
PERCEPTION_S = 30.0
"""Perception, grasps and place points, seconds: the sim's clustering and grasp search take 0.3-5 s
of compute on a loaded 2-core machine (its grasp search alone is capped at 5 s), plus the capture."""
SAMPLING_S = 60.0
"""Estimators that average camera frames (flat/rim grasp: 10 frames of physics and detection), seconds."""
MOTION_S = 120.0
"""Plan and execute a move, seconds: up to 10 s of planning plus execution at FRIDA's slow default
velocity, with a simulated server running below real time (FRIDA's task manager waits 60 s for a
whole pick; a shelf place took 60-120 s on the robot)."""
ACCEPT_S = 10.0
"""A goal not accepted or rejected within this has no live server behind it, seconds."""
LOST_GRACE_S = 1.0
"""The server must stay out of the graph this long before an open call counts as lost, seconds."""
CANCEL_WAIT_S = 2.0
"""How long a cancel waits for the server to acknowledge before giving up, seconds (close only)."""


@dataclass(frozen=True)
class Deadlines:
    """The wall-time deadlines of one bundle's calls, seconds; see the module constants for why."""

    discovery: float = DISCOVERY_S
    recheck: float = RECHECK_S
    quick: float = QUICK_S
    perception: float = PERCEPTION_S
    sampling: float = SAMPLING_S
    motion: float = MOTION_S
    accept: float = ACCEPT_S
    lost_grace: float = LOST_GRACE_S


def _unavailable(name: str, endpoint: str, waited: float) -> Failure:
    return Failure(FailureKind.EXECUTION, Code.BACKEND_UNAVAILABLE,
                   f"{name}: no server at {endpoint} after {waited:g} s (is it running, on this ROS_DOMAIN_ID?)")


def _timeout(name: str, endpoint: str, what: str, waited: float) -> Failure:
    return Failure(FailureKind.TIMEOUT, Code.TIMEOUT, f"{name}: no {what} from {endpoint} within {waited:g} s")


def _lost(name: str, endpoint: str) -> Failure:
    return Failure(FailureKind.EXECUTION, Code.SERVER_LOST, f"{name}: the server at {endpoint} left mid-call")


class _Watch:
    """Wall-time deadline and the 'server left' grace period of one call."""

    def __init__(self, grace: float) -> None:
        self.grace = grace
        self.gone_since: float | None = None

    def lost(self, ready: bool) -> bool:
        """Return whether the server has been gone longer than the grace period."""
        if ready:
            self.gone_since = None
            return False
        now = time.monotonic()
        if self.gone_since is None:
            self.gone_since = now
        return now - self.gone_since > self.grace


class _CallJob(JobBase[T]):
    """What a service call and a goal share: the endpoint, the deadlines, the endpoints discovery was paid for."""

    def __init__(self, name: str, endpoint: str, deadlines: Deadlines, known: set[str] | None,
                 on_cancel: Callable[[], None]) -> None:
        super().__init__(name, on_cancel=on_cancel)
        self.endpoint = endpoint
        self._deadlines = deadlines
        self._known = known if known is not None else set()
        self._watch = _Watch(deadlines.lost_grace)
        self._t0 = time.monotonic()

    def _discovered(self, ready: bool, waited: float) -> bool:
        """Return ``ready``; fail BACKEND_UNAVAILABLE once the server is overdue (remembering the endpoint either way)."""
        if ready:
            self._known.add(self.endpoint)
            return True
        limit = self._deadlines.recheck if self.endpoint in self._known else self._deadlines.discovery
        if waited > limit:
            self._known.add(self.endpoint)
            self._fail(_unavailable(self.name, self.endpoint, limit))
        return False


class ServiceJob(_CallJob[T]):
    """A service call: wait for the server, call, wait for the response, turn it into a value.

    ``answer(response)`` returns the value or raises BackendError (a failure the server
    reported); ``on_cancel`` runs on cancel (e.g. stop the arm for a motion service).
    """

    def __init__(self, name: str, endpoint: str, client: Any, request: Any, answer: Callable[[Any], T], *,
                 deadline: float, deadlines: Deadlines, on_cancel: Callable[[], None] | None = None,
                 known: set[str] | None = None) -> None:
        super().__init__(name, endpoint, deadlines, known, self._cancelled)
        self._client, self._request, self._answer = client, request, answer
        self._deadline, self._user_cancel = deadline, on_cancel
        self._future: Any = None
        self.poll()

    def _advance(self) -> None:
        now = time.monotonic()
        if self._future is None:
            if self._discovered(self._client.service_is_ready(), now - self._t0):
                self._future, self._t0 = self._client.call_async(self._request), now
            return
        if self._future.done():
            response = self._future.result()
            self._succeed(self._answer(response))
        elif self._watch.lost(self._client.service_is_ready()):
            self._drop()
            self._fail(_lost(self.name, self.endpoint))
        elif now - self._t0 > self._deadline:
            self._drop()
            self._fail(_timeout(self.name, self.endpoint, "response", self._deadline))

    def _drop(self) -> None:
        if self._future is not None and not self._future.done():
            self._client.remove_pending_request(self._future)

    def _cancelled(self) -> None:
        self._drop()
        if self._user_cancel is not None:
            self._user_cancel()


class GoalJob(_CallJob[T]):
    """An action goal: wait for the server, send, wait for acceptance, then for the result.

    ``answer(result)`` turns the action's result message into the value or raises
    BackendError; it sees aborted results too (a server that aborts still says why in
    ``success``).  ``cancel()`` cancels the goal on the server, also when the goal is
    still on its way (it is cancelled as soon as it is accepted).
    """

    def __init__(self, name: str, endpoint: str, client: Any, goal: Any, answer: Callable[[Any], T], *,
                 deadline: float, deadlines: Deadlines, known: set[str] | None = None) -> None:
        super().__init__(name, endpoint, deadlines, known, self._cancel_remote)
        self._client, self._goal, self._answer = client, goal, answer
        self._deadline = deadline
        self._sent: Any = None
        self._handle: Any = None
        self._result: Any = None
        self.feedback = ""
        """The last feedback's execution_state (FRIDA's feedback field); may miss the first ones."""
        self.cancel_sent = False
        self.poll()

    @property
    def running(self) -> bool:
        """Whether the goal is still open (without advancing it)."""
        return self._status is JobStatus.RUNNING

    def _on_feedback(self, msg: Any) -> None:
        self.feedback = str(getattr(msg.feedback, "execution_state", ""))

    def _advance(self) -> None:
        now = time.monotonic()
        if self._sent is None:
            if self._discovered(self._client.server_is_ready(), now - self._t0):
                self._sent, self._t0 = self._client.send_goal_async(self._goal, feedback_callback=self._on_feedback), now
            return
        if self._handle is None:
            self._await_acceptance(now)
            return
        if self._result.done():
            self._finish(self._result.result())
        elif self._watch.lost(self._client.server_is_ready()):
            self._fail(_lost(self.name, self.endpoint))
        elif now - self._t0 > self._deadline:
            self._cancel_remote()
            self._fail(_timeout(self.name, self.endpoint, "result", self._deadline))

    def _await_acceptance(self, now: float) -> None:
        if self._sent.done():
            handle = self._sent.result()
            if not handle.accepted:
                self._fail(Failure(FailureKind.EXECUTION, Code.GOAL_REJECTED,
                                   f"{self.name}: {self.endpoint} rejected the goal"))
                return
            self._handle, self._result, self._t0 = handle, handle.get_result_async(), now
        elif self._watch.lost(self._client.server_is_ready()):
            self._fail(_lost(self.name, self.endpoint))
        elif now - self._t0 > self._deadlines.accept:
            self._cancel_remote()
            self._fail(_timeout(self.name, self.endpoint, "goal acceptance", self._deadlines.accept))

    def _finish(self, wrapped: Any) -> None:
        status = wrapped.status
        if status == GoalStatus.STATUS_CANCELED:
            self._fail(Failure(FailureKind.CANCELED, Code.CANCELED, f"{self.name}: canceled by the server"))
            return
        if status not in (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_ABORTED):
            self._fail(Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"{self.name}: goal ended in status {status}"))
            return
        self._succeed(self._answer(wrapped.result))

    def _cancel_remote(self) -> None:
        """Ask the server to cancel the goal (now, or once it is accepted); idempotent."""
        if self.cancel_sent:
            return
        if self._handle is not None:
            self.cancel_sent = True
            self._handle.cancel_goal_async()
        elif self._sent is not None:
            self.cancel_sent = True
            self._sent.add_done_callback(_cancel_when_accepted)


def _cancel_when_accepted(future: Any) -> None:
    handle = future.result()
    if handle is not None and handle.accepted:
        handle.cancel_goal_async()


class Caller:
    """Makes the Jobs of one bundle's calls on its node, and remembers the goals still open."""

    def __init__(self, node: Any, deadlines: Deadlines) -> None:
        self.node = node
        self.deadlines = deadlines
        self._goals: list[GoalJob[Any]] = []
        self._pool: Any = None
        self._known: set[str] = set()
        """Endpoints discovered, or waited the full discovery for, once (later calls recheck them briefly)."""

    def compute(self, name: str, fn: Callable[[], T]) -> WorkerJob[T]:
        """Run ``fn`` in this bundle's worker thread (one, so results come in call order)."""
        if self._pool is None:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="frida_bt-ros2")
        return WorkerJob(name, fn, self._pool)

    def call(self, name: str, srv_type: Any, endpoint: str, request: Any, answer: Callable[[Any], T], *,
             deadline: float, on_cancel: Callable[[], None] | None = None) -> ServiceJob[T]:
        """Start a service call to ``endpoint``; ``answer`` turns the response into the value."""
        client = self.node.service(srv_type, endpoint)
        return ServiceJob(name, endpoint, client, request, answer, deadline=deadline, deadlines=self.deadlines,
                          on_cancel=on_cancel, known=self._known)

    def goal(self, name: str, action_type: Any, endpoint: str, goal: Any, answer: Callable[[Any], T], *,
             deadline: float) -> GoalJob[T]:
        """Send an action goal to ``endpoint``; ``answer`` turns the result message into the value."""
        client = self.node.action(action_type, endpoint)
        job = GoalJob(name, endpoint, client, goal, answer, deadline=deadline, deadlines=self.deadlines,
                      known=self._known)
        self._goals = [g for g in self._goals if g.running] + [job]
        return job

    def cancel_goals(self) -> int:
        """Cancel every goal still running; return how many were."""
        running = [g for g in self._goals if g.running]
        for g in running:
            g.cancel()
        self._goals = []
        return len(running)


class WorkerJob(JobBase[T]):
    """Client-side computation on an answer (a cluster's primitives) in a worker thread.

    The tick only polls it, so a host ticking the tree is never held up by numpy work.
    """

    def __init__(self, name: str, fn: Callable[[], T], pool: Any) -> None:
        super().__init__(name, on_cancel=lambda: self._future.cancel())
        self._future = pool.submit(fn)

    def _advance(self) -> None:
        if self._future.done():
            self._succeed(self._future.result())
