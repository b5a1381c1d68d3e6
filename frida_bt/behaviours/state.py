"""State conditions: ask the backends what holds now, so recovery need not name the node that failed.

``is_attached`` asks the planning scene whether the object is attached to the
gripper; ``is_holding`` asks the gripper whether its fingers are closed on
something.  Both are branch choices: "no" steers a selector or an ``if`` and
records nothing, so the failure recovery reads (``last_failure``) stays the
attempt's own.  A backend that cannot tell raises STATE_UNKNOWN, which is
recorded with its reason: an unknown state is never answered "yes" or "no".
"""

from __future__ import annotations

from dataclasses import dataclass

from frida_bt.behaviours.base import BEHAVIOURS, param
from frida_bt.behaviours.conditions import NOT_MATCHED, Choice
from frida_bt.behaviours.scene import OBJECT_PORTS, object_named
from frida_bt.codes import CODES
from frida_bt.constants import GRIPPER_MAX_OPENING
from frida_bt.errors import BackendError
from frida_bt.types import Failure, FailureKind, GripperState

STATE_UNKNOWN = "STATE_UNKNOWN"
"""A state condition asked what its backend cannot tell (e.g. contact from a driver that reports none)."""
CODES.add(STATE_UNKNOWN, "a state condition asked what its backend cannot tell")


@BEHAVIOURS.register("is_attached")
class IsAttached(Choice):
    """Hold when the planning scene has the object attached to the gripper.

    The object is ``object_id``, else the target's label, else the pick result's
    object (as for ``detach_object``); with none of them, any attached object.
    """

    @dataclass(frozen=True)
    class Params:
        object_id: str = param("", doc="scene object id; '' = the target's label, the pick result's object, "
                                       "or (with neither) any attached object")

    inputs = OBJECT_PORTS
    needs = ("motion",)

    def check(self) -> Failure | None:
        """Ask the motion backend which objects are attached."""
        attached: tuple[str, ...] = self.backends.motion.attached()
        wanted = object_named(self)
        if (wanted in attached) if wanted else bool(attached):
            return None
        what = f"'{wanted}' is" if wanted else "nothing is"
        return Failure(FailureKind.PRECONDITION, NOT_MATCHED,
                       f"{what} not attached (attached: {', '.join(attached) or 'none'})")


@BEHAVIOURS.register("is_holding")
class IsHolding(Choice):
    """Hold when the gripper's fingers are closed on something: contact at an opening in (min_width, max_width).

    A state, not a postcondition: ``object_in_gripper`` records GRASP_FAILED when it does not
    hold; ``is_holding`` only answers.  A gripper that cannot sense contact fails STATE_UNKNOWN.
    """

    @dataclass(frozen=True)
    class Params:
        min_width: float = param(0.003, doc="narrower than this means the fingers shut on nothing, m", min=0.0)
        max_width: float = param(GRIPPER_MAX_OPENING - 0.003, doc="wider means they stalled on something else, m",
                                 min=0.0)

    resources = frozenset({"gripper"})
    needs = ("gripper",)

    def check(self) -> Failure | None:
        """Read the gripper state."""
        state: GripperState = self.backends.gripper.state()
        p = self.params
        if not state.contact_known:
            raise BackendError(FailureKind.PRECONDITION, STATE_UNKNOWN,
                               "the gripper reports no contact sensing: cannot tell whether it holds an object")
        if not state.contact:
            return Failure(FailureKind.PRECONDITION, NOT_MATCHED, "no contact")
        if not p.min_width < state.width < p.max_width:
            return Failure(FailureKind.PRECONDITION, NOT_MATCHED,
                           f"opening {state.width * 1000:.1f} mm outside ({p.min_width * 1000:.0f}, "
                           f"{p.max_width * 1000:.0f}) mm")
        return None
