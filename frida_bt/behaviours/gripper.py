"""Gripper leaves: open and close.

Closing succeeds when the fingers stop, on an object or shut: whether an
object is held is a separate check (``object_in_gripper``) so a tree can
branch on it, and FRIDA's fire-and-forget "always success" gripper is not
mistaken for a grasp.
"""

from __future__ import annotations

from frida_bt.backends.base import Job
from frida_bt.behaviours.base import BEHAVIOURS, Action
from frida_bt.types import GripperState

GRIPPER = frozenset({"gripper"})


@BEHAVIOURS.register("open_gripper")
class OpenGripper(Action):
    """Open the gripper fully."""

    resources = GRIPPER
    needs = ("gripper",)

    def start(self) -> Job[GripperState]:
        """Start opening."""
        return self.backends.gripper.open()


@BEHAVIOURS.register("close_gripper")
class CloseGripper(Action):
    """Close the gripper until the fingers stall on an object or shut."""

    resources = GRIPPER
    needs = ("gripper",)

    def start(self) -> Job[GripperState]:
        """Start closing."""
        return self.backends.gripper.close()
