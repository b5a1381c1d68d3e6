"""Failure injection on any backend bundle: ``frida-bt run ... --inject SPEC``.

The fakes script every call themselves; a real bundle (the sim, later ROS 2)
gets the same script grammar (``frida_bt.backends.fake`` documents it) through
this thin wrapper: a scripted call fails, raises or hangs *before* it reaches
the backend, an ``ok`` call goes through (after its ``~S`` latency, on the
run's clock).  This exercises a tree's retries and recoveries against the real
world, e.g. ``detect=miss*2,ok`` makes the sim's first two detections miss.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

from frida_bt.backends.bundle import TASK_BACKENDS, Backends
from frida_bt.backends.fake.script import CALLS, Outcome, Script, parse
from frida_bt.backends.fake.world import KIND_OF_CODE, MISS_CODE
from frida_bt.backends.jobs import ChainJob, StepJob, WaitJob, failed
from frida_bt.clock import Clock, SimClock
from frida_bt.errors import BackendError, UsageError
from frida_bt.types import Code, FailureKind, GripperState

WRAPPED = TASK_BACKENDS
"""The setup kwargs whose backends calls can be scripted."""

REAL_KINDS = ("ok", "miss", "fail", "raise", "hang")
"""Outcomes a real backend can be given on its Job calls; 'far' needs the fakes' bookkeeping world."""

STATE_KINDS = ("ok", "slip", "miss", "fail", "raise")
"""Outcomes of the gripper's state() (what object_in_gripper reads): 'slip' and 'miss' report no contact."""


def script_for_real_backends(spec: str) -> Script:
    """Parse ``spec`` for a real backend: UsageError for outcomes only the fakes can play."""
    calls, options = parse(spec)
    if options:
        raise UsageError("--inject on a real backend takes a script string, not objects")
    for call, outcomes in calls.items():
        allowed = STATE_KINDS if call == "state" else REAL_KINDS if call in CALLS else (*REAL_KINDS, "slip")
        for o in outcomes:
            if o.kind not in allowed:
                raise UsageError(f"--inject: '{o.kind}' for {call} works with the fake backend only; "
                                 f"real backends take {', '.join(allowed)} there")
    return Script(calls)


def inject(backends: Mapping[str, Any], script: Script) -> Backends:
    """Return ``backends`` with each task backend wrapped to follow ``script`` (and ``script`` as its script)."""
    bundle = Backends.of(backends)
    clock = bundle.clock or SimClock()
    wrapped = {name: Injected(bundle[name], script, clock) for name in WRAPPED if bundle.has(name)}
    return bundle.replace(**wrapped, script=script, clock=clock)


class Injected:
    """A backend whose scripted calls take their outcome from the script; everything else passes through."""

    def __init__(self, inner: Any, script: Script, clock: Clock) -> None:
        self._inner, self._script, self._clock = inner, script, clock

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._inner, name)
        if name == "state" and callable(attr):
            return lambda: self._state(self._script.next("state"), attr)
        scripted = name in MISS_CODE or name in _OTHER_CALLS
        if not scripted or not callable(attr):
            return attr
        return lambda *args, **kwargs: self._call(name, self._script.next(name), lambda: attr(*args, **kwargs))

    @staticmethod
    def _state(outcome: Outcome, read: Callable[[], GripperState]) -> GripperState:
        """The gripper's report under ``outcome``: a slip (or miss) loses the contact."""
        if outcome.kind in ("raise", "fail", "hang"):
            code = outcome.code or (Code.TIMEOUT if outcome.kind == "hang" else Code.BACKEND_ERROR)
            raise BackendError(KIND_OF_CODE.get(code, FailureKind.EXECUTION), code, f"injected state: scripted {outcome.kind}")
        state = read()
        return replace(state, contact=False) if outcome.kind in ("slip", "miss") else state

    def _call(self, name: str, outcome: Outcome, start: Callable[[], Any]) -> Any:
        if outcome.kind == "raise":
            raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"injected {name}: scripted exception")
        if outcome.kind == "hang":
            return StepJob(f"{name} (injected hang)", lambda: StepJob.PENDING)
        if outcome.kind in ("miss", "fail", "slip"):  # a node entry's slip on a Job call: its miss
            code = outcome.code if outcome.kind == "fail" else MISS_CODE.get(name, Code.BACKEND_ERROR)
            kind = KIND_OF_CODE.get(code, FailureKind.EXECUTION)
            return failed(name, kind, code, f"injected {name}: scripted {outcome.kind} ({code})")
        if not outcome.latency:
            return start()
        latency = WaitJob(f"{name} latency", self._clock, outcome.latency)  # counted from the call, not the first poll
        return ChainJob(f"{name} (delayed)", [lambda: latency, start])


_OTHER_CALLS = frozenset({"add_objects", "remove_objects", "attach", "detach", "clear_octomap", "update_octomap",
                          "snap_to_plane", "open", "close"})
"""Scriptable Job calls without a 'miss' meaning (see MISS_CODE for the others)."""

