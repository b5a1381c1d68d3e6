"""Gripper over FRIDA's gripper service and /joint_states.

=================  ==============================================  =========================
Protocol call      endpoint                                        type
=================  ==============================================  =========================
open / close       /manipulation/gripper/set_state (true = open)   std_srvs/SetBool
state              /joint_states entry ``gripper`` (extension)     sensor_msgs/JointState
=================  ==============================================  =========================
"""

from __future__ import annotations

import json
import time
from typing import Any

from std_srvs.srv import SetBool

from frida_bt.backends.base import Job, JobStatus
from frida_bt.backends.jobs import JobBase
from frida_bt.backends.ros2.calls import Caller
from frida_bt.backends.ros2.joints import JointStates
from frida_bt.constants import GRIPPER_MAX_OPENING, GRIPPER_SET_STATE_SERVICE, JOINT_STATES_TOPIC
from frida_bt.errors import BackendError
from frida_bt.types import Code, Failure, FailureKind, GripperState

CLOSED_WIDTH = 0.003
"""An opening below this, metres, is a gripper shut on nothing."""


class RosGripper:
    """Gripper over FRIDA's set_state (std_srvs/SetBool, true = open) and /joint_states."""

    def __init__(self, caller: Caller, joints: JointStates) -> None:
        self.caller = caller
        self.joint_states = joints
        self._closing = False

    def open(self) -> Job[GripperState]:
        """Open fully; the value is the state the next /joint_states message reports."""
        return self._command(True)

    def close(self) -> Job[GripperState]:
        """Close; the value is the state the next /joint_states message reports."""
        return self._command(False)

    def _command(self, open_: bool) -> Job[GripperState]:
        """Call set_state, then report the state the gripper is left in (:class:`_Settle`)."""
        name = "open" if open_ else "close"

        def answer(response: Any) -> GripperState | None:
            if not response.success:
                raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR,
                                   f"gripper {name}: {response.message or 'success=false'}")
            self._closing = not open_
            return _state_in(response.message)

        call = self.caller.call(name, SetBool, GRIPPER_SET_STATE_SERVICE, SetBool.Request(data=open_), answer,
                                deadline=self.caller.deadlines.quick)
        return _Settle(name, call, self, self.caller.deadlines.quick)

    def state(self) -> GripperState:
        """Return the opening and contact of the /joint_states ``gripper`` entry.

        FRIDA's driver publishes no gripper entry: then the state is the last command
        (open: fully open; closed: shut), with ``contact_known`` False: ``holding`` then fails
        STATE_UNKNOWN instead of answering.
        """
        entry = self.joint_states.gripper()
        if entry is None:
            return GripperState(width=0.0 if self._closing else GRIPPER_MAX_OPENING, contact=False,
                                closed=self._closing, contact_known=False)
        width, effort = entry
        return GripperState(width=width, contact=effort > 0.5, closed=self._closing and width < CLOSED_WIDTH)


class _Settle(JobBase[GripperState]):
    """A set_state call, then the state it left the gripper in.

    A frida_bt server answers when the fingers have stopped, with the state as JSON in
    ``message``: that is the value.  Otherwise the value is the state after the first
    /joint_states message that came after the answer (FRIDA's driver has no gripper entry
    there: the state is then the command's, :meth:`RosGripper.state`); with nobody
    publishing /joint_states nothing is awaited.
    """

    def __init__(self, name: str, call: Job[GripperState | None], gripper: RosGripper, timeout: float) -> None:
        super().__init__(name, on_cancel=call.cancel)
        self._call, self._gripper, self._timeout = call, gripper, timeout
        self._seen: int | None = None
        self._since = 0.0

    def _advance(self) -> None:
        states = self._gripper.joint_states
        if self._seen is None:
            status = self._call.poll()
            if status is JobStatus.RUNNING:
                return
            if status is not JobStatus.SUCCEEDED:
                self._fail(self._call.failure or Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, self.name))
                return
            sent = self._call.result()
            if sent is not None:
                self._succeed(sent)
                return
            self._seen, self._since = states.count, time.monotonic()
        if states.count > self._seen or not self._gripper.caller.node.publishers(JOINT_STATES_TOPIC):
            self._succeed(self._gripper.state())
        elif time.monotonic() - self._since > self._timeout:
            self._fail(Failure(FailureKind.TIMEOUT, Code.TIMEOUT,
                               f"gripper {self.name}: no /joint_states within {self._timeout:g} s"))


def _state_in(message: str) -> GripperState | None:
    """The GripperState a frida_bt server's set_state answer carries as JSON, else None."""
    try:
        data = json.loads(message) if message.strip().startswith("{") else None
        return None if data is None else GripperState(float(data["width"]), bool(data["contact"]),
                                                      bool(data["closed"]))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError):
        return None
