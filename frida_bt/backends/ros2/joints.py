"""The arm's and the gripper's measured state, from ``/joint_states``.

A real xArm driver (and ``frida-bt serve sim``) publishes sensor_msgs/JointState
with joint1..joint6; the sim adds the gripper as one more entry
(``GRIPPER_JOINT_NAME``: position = pad-to-pad opening in metres, effort = 1
while both pads touch), which FRIDA's driver does not have.  Messages arrive in
the spin thread; readers get the latest values under a lock.
"""

from __future__ import annotations

import threading
import time

from sensor_msgs.msg import JointState

from frida_bt.backends.ros2.node import RosNode
from frida_bt.constants import GRIPPER_JOINT_NAME, JOINT_NAMES, JOINT_STATES_TOPIC
from frida_bt.errors import BackendError
from frida_bt.types import Code, FailureKind


class JointStates:
    """The latest arm joints and gripper entry seen on ``/joint_states``."""

    def __init__(self, node: RosNode, topic: str = JOINT_STATES_TOPIC) -> None:
        self._lock = threading.Condition()
        self._arm: dict[str, float] = {}
        self._gripper: tuple[float, float] | None = None
        self.count = 0
        """Messages received so far (a reader waits for a message newer than one it saw)."""
        node.subscribe(JointState, topic, self._on_message)

    def _on_message(self, msg: JointState) -> None:
        with self._lock:
            for i, name in enumerate(msg.name):
                if i >= len(msg.position):
                    break
                if name == GRIPPER_JOINT_NAME:
                    effort = msg.effort[i] if i < len(msg.effort) else 0.0
                    self._gripper = (float(msg.position[i]), float(effort))
                elif name in JOINT_NAMES:
                    self._arm[name] = float(msg.position[i])
            self.count += 1
            self._lock.notify_all()

    def wait(self, after: int, timeout: float) -> bool:
        """Wait up to ``timeout`` seconds for a message beyond the first ``after``; return whether one came."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while self.count <= after:
                left = deadline - time.monotonic()
                if left <= 0 or not self._lock.wait(left):
                    return self.count > after
            return True

    def arm(self, timeout: float) -> tuple[float, ...]:
        """Return joint1..joint6, rad, waiting up to ``timeout`` s for the first full message.

        Raises:
            BackendError: BACKEND_UNAVAILABLE when no message with all six joints came.
        """
        deadline = time.monotonic() + timeout
        while True:
            with self._lock:
                if all(n in self._arm for n in JOINT_NAMES):
                    return tuple(self._arm[n] for n in JOINT_NAMES)
                seen = self.count
            if time.monotonic() >= deadline or not self.wait(seen, deadline - time.monotonic()):
                raise BackendError(FailureKind.EXECUTION, Code.BACKEND_UNAVAILABLE,
                                   f"no {JOINT_STATES_TOPIC} message with {', '.join(JOINT_NAMES)} within "
                                   f"{timeout:g} s")

    def gripper(self) -> tuple[float, float] | None:
        """Return the gripper's (opening m, effort) entry, or None when nobody publishes it."""
        with self._lock:
            return self._gripper
