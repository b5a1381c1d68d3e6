"""Conditions: world-state checks after acting, and branch choices.

Postconditions (``object_in_gripper``, ``object_on_table``, ``object_upright``, ``object_unmoved``) ask the backends
(gripper state, a fresh detection), never ground truth, and record a Failure
with a code when they do not hold.  Branch choices (``is_one_of``,
``is_true``, ``failure_is``, ``is_tall``, ``is_low``) only steer a selector: their FAILURE is not a
fault, so they do not overwrite ``last_failure`` (recovery branches read it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from py_trees.common import Status

from frida_bt.backends.base import Job
from frida_bt.backends.caller import calling
from frida_bt.behaviours.base import BEHAVIOURS, FAULTS, Action, Condition, Port, failure_from, param
from frida_bt.blackboard import keys
from frida_bt.codes import CODES
from frida_bt.constants import GRIPPER_MAX_OPENING
from frida_bt.types import Cluster, Code, Detection, Failure, FailureKind, GripperState

GRASP_CODES = (Code.GRASP_FAILED, Code.GRASP_SLIPPED, Code.NO_CONTACT)
OBJECT_DISTURBED = "OBJECT_DISTURBED"
"""A failed attempt moved things in physics: the cluster and its remaining candidates are stale."""
NOT_MATCHED = "NOT_MATCHED"
"""The code a declined branch choice carries in its (unrecorded) reason."""
CODES.add(OBJECT_DISTURBED, "a failed attempt may have moved the object: its cluster is stale")
CODES.add(NOT_MATCHED, "a branch choice declined (never recorded as the run's failure)")


class Choice(Condition):
    """A condition that steers a selector: FAILURE sets feedback but records no Failure."""

    def update(self) -> Status:
        """Evaluate ``check()``; a False answer is a choice, not a fault."""
        self.failure = None
        try:
            with calling(self.caller()):
                problem = self.check()
        except FAULTS as e:  # a backend's fault while checking is recorded; a bug raises
            return self.fail(failure_from(e))
        if problem is None:
            self.feedback_message = "yes"
            return Status.SUCCESS
        self.feedback_message = f"no: {problem.message}"
        return Status.FAILURE


@BEHAVIOURS.register("object_in_gripper")
class ObjectInGripper(Condition):
    """Hold when the gripper reports contact at an opening that fits an object.

    Contact alone is not enough: fingers that stall on the table report contact
    too (measured in the sim: 87 mm open, "contact").  The opening must lie in
    (min_width, max_width) and, when the grasp being tried is known, within
    ``width_tolerance`` of the width it expected.
    """

    @dataclass(frozen=True)
    class Params:
        min_width: float = param(0.003, doc="narrower than this means the fingers shut on nothing, m", min=0.0)
        max_width: float = param(GRIPPER_MAX_OPENING - 0.003, doc="wider means they stalled on something else, m",
                                 min=0.0)
        width_tolerance: float = param(0.02, doc="allowed difference from the grasp's expected width, m", min=0.0)
        code: str = param(Code.GRASP_FAILED, doc="failure code to report", choices=GRASP_CODES, refers="code")

    GRASP = Port("grasp", keys.GRASP, required=False, doc="the grasp tried, for its expected width")
    inputs = (GRASP,)
    resources = frozenset({"gripper"})
    needs = ("gripper",)

    def check(self) -> Failure | None:
        """Read the gripper state."""
        state: GripperState = self.backends.gripper.state()
        p = self.params
        why = ""
        if not state.contact:
            why = "no contact"
        elif not p.min_width < state.width < p.max_width:
            why = f"opening {state.width * 1000:.1f} mm outside ({p.min_width * 1000:.0f}, {p.max_width * 1000:.0f}) mm"
        elif self.ports.has("grasp"):
            expected = self.read(self.GRASP).width
            if abs(state.width - expected) > p.width_tolerance:
                why = f"opening {state.width * 1000:.1f} mm, expected {expected * 1000:.1f} mm"
        if not why:
            return None
        return Failure(FailureKind.POSTCONDITION, p.code, f"object not in gripper: {why}")


@BEHAVIOURS.register("scene_undisturbed")
class SceneUndisturbed(Condition):
    """Fail with OBJECT_DISTURBED when the attempt that just failed moved things in physics.

    Read from the attempt's own failure, never from ground truth: COLLISION is the arm
    stopped by a contact (its tracking error), GRASP_SLIPPED an object lifted and lost.
    Either may have pushed, tipped or dropped the target, so the cluster the remaining
    candidates were computed from no longer describes it; a tree re-perceives instead.
    """

    @dataclass(frozen=True)
    class Params:
        codes: tuple[str, ...] = param((Code.COLLISION, Code.GRASP_SLIPPED), refers="code",
                                       doc="failure codes that mean the scene may have moved")

    FAILURE = Port("failure", keys.LAST_FAILURE, required=False, doc="the failure of the attempt")
    inputs = (FAILURE,)

    def check(self) -> Failure | None:
        """Compare the last failure's code."""
        if not self.ports.has("failure"):
            return None
        last = self.read(self.FAILURE)
        if last.code not in self.params.codes:
            return None
        return Failure(FailureKind.EXECUTION, OBJECT_DISTURBED,
                       f"the attempt failed with {last.code} at {last.node.rsplit('/', 1)[-1]}: the object may "
                       "have moved")


@BEHAVIOURS.register("object_unmoved")
class ObjectUnmoved(Action):
    """Re-detect the target and fail with OBJECT_DISTURBED when it is no longer where it was detected.

    An attempt whose fingers shut on nothing recorded no contact, yet its approach may have pushed
    the object or tipped it over, or it was falling already: ``scene_undisturbed`` sees neither.
    The detection is compared with the one the cluster came from, so the camera should look from
    the same pose (grasp_attempt.yaml looks from table_stare, where look_and_grasp detected it).
    """

    @dataclass(frozen=True)
    class Params:
        max_shift: float = param(0.015, doc="allowed distance between the two detections' points, m", min=0.0)

    TARGET = Port("target", keys.TARGET, doc="the detection the cluster and its candidates came from")
    inputs = (TARGET,)
    resources = frozenset({"camera"})
    needs = ("perception",)

    def start(self) -> Job[Detection]:
        """Look for the target again."""
        return self.backends.perception.detect(self.read(self.TARGET).label)

    def finish(self, value: Detection) -> Failure | None:
        """Compare the two points."""
        before = self.read(self.TARGET).point.xyz
        shift = math.dist(before, value.point.xyz)
        if shift <= self.params.max_shift:
            return None
        return Failure(FailureKind.EXECUTION, OBJECT_DISTURBED,
                       f"'{value.label}' is seen {shift * 1000:.0f} mm from where it was detected "
                       f"(z {before[2]:.3f} -> {value.point.xyz[2]:.3f} m): it moved or fell")


@BEHAVIOURS.register("is_one_of")
class IsOneOf(Choice):
    """A static check on params: is ``value`` one of ``options`` (e.g. $object in $CUTLERY_NAMES)."""

    @dataclass(frozen=True)
    class Params:
        value: str = param(doc="the value to test")
        options: tuple[str, ...] = param(doc="accepted values")

    def check(self) -> Failure | None:
        """Compare."""
        if self.params.value in self.params.options:
            return None
        return Failure(FailureKind.PRECONDITION, NOT_MATCHED, f"'{self.params.value}' not in {self.params.options}")


@BEHAVIOURS.register("is_true")
class IsTrue(Choice):
    """A static check on a bool param (e.g. $object_already_grasped)."""

    @dataclass(frozen=True)
    class Params:
        value: bool = param(doc="the flag to test")

    def check(self) -> Failure | None:
        """Return None when the flag is set."""
        return None if self.params.value else Failure(FailureKind.PRECONDITION, NOT_MATCHED, "flag is false")


@BEHAVIOURS.register("failure_is")
class FailureIs(Choice):
    """Hold when the run's ``last_failure`` has one of ``codes`` / comes from a node in ``at`` (recovery by code)."""

    @dataclass(frozen=True)
    class Params:
        codes: tuple[str, ...] = param((), doc="failure codes to match, e.g. [GRASP_SLIPPED]; empty = any",
                                       refers="code")
        at: tuple[str, ...] = param((), doc="match only failures of nodes with these names (path ends); empty = any",
                                    refers="node")

    FAILURE = Port("failure", keys.LAST_FAILURE, required=False, doc="the most recent failure")
    inputs = (FAILURE,)

    def check(self) -> Failure | None:
        """Compare the last failure's code and node."""
        if not self.ports.has("failure"):
            return Failure(FailureKind.PRECONDITION, NOT_MATCHED, "nothing has failed")
        last = self.read(self.FAILURE)
        if self.params.codes and last.code not in self.params.codes:
            return Failure(FailureKind.PRECONDITION, NOT_MATCHED, f"last failure is {last.code}")
        if self.params.at and not any(last.node.split("/")[-1] == name for name in self.params.at):
            return Failure(FailureKind.PRECONDITION, NOT_MATCHED, f"last failure is at {last.node}")
        return None


@BEHAVIOURS.register("fail_with")
class FailWith(Condition):
    """Fail with ``code``: the last option of a selector, naming what its other options did not do.

    pick's return to nav_pose ends ``selector: [retry: move_joints, fail_with: {code: NOT_RETURNED}]``,
    so a pick whose return failed says so instead of the move's PLAN_FAILED (or a hidden SUCCESS).
    """

    @dataclass(frozen=True)
    class Params:
        code: str = param(doc="the failure code to record, e.g. NOT_RETURNED", refers="code")
        message: str = param("", doc="what did not happen, for the reader of the result")

    def check(self) -> Failure | None:
        """Always fail with the given code."""
        return Failure(FailureKind.EXECUTION, self.params.code, self.params.message or self.params.code)


class _HeightChoice(Choice):
    """A branch choice on the cluster's height: holds when ``holds(height)``, else says ``why_not(height)``."""

    CLUSTER = Port("cluster", keys.CLUSTER, doc="the object's cluster")
    inputs = (CLUSTER,)

    def check(self) -> Failure | None:
        """Compare the cluster's height."""
        height = self.read(self.CLUSTER).height
        return None if self.holds(height) else Failure(FailureKind.PRECONDITION, NOT_MATCHED, self.why_not(height))

    def holds(self, height: float) -> bool:
        raise NotImplementedError

    def why_not(self, height: float) -> str:
        raise NotImplementedError


@BEHAVIOURS.register("is_tall")
class IsTall(_HeightChoice):
    """Hold when the cluster is at least ``min_height`` tall (FRIDA skips frontal grasps below 6 cm)."""

    @dataclass(frozen=True)
    class Params:
        min_height: float = param(0.06, doc="minimum object height, m", min=0.0)

    def holds(self, height: float) -> bool:
        return bool(height >= self.params.min_height)

    def why_not(self, height: float) -> str:
        return f"{height:.3f} m < {self.params.min_height} m"


@BEHAVIOURS.register("is_low")
class IsLow(_HeightChoice):
    """Hold when the cluster is at most ``max_height`` tall (a slab or block: the low config's fallback)."""

    @dataclass(frozen=True)
    class Params:
        max_height: float = param(0.04, doc="maximum object height, m", min=0.0)

    def holds(self, height: float) -> bool:
        return bool(height <= self.params.max_height)

    def why_not(self, height: float) -> str:
        return f"{height:.3f} m > {self.params.max_height} m"


@BEHAVIOURS.register("object_on_table")
class ObjectOnTable(Action):
    """Re-detect the placed object and check it rests on the plane near the place point."""

    @dataclass(frozen=True)
    class Params:
        label: str = param("", doc="object to look for; '' = the pick result's object")
        tolerance: float = param(0.03, doc="allowed height error, m", min=0.0)
        max_offset: float = param(0.10, doc="allowed horizontal distance from the place point, m", min=0.0)

    PLANE = Port("plane", keys.PLANE, doc="the support plane")
    HELD = Port("pick_result", keys.PICK_RESULT, doc="the object and its height")
    PLACE_POINT = Port("place_point", keys.PLACE_POINT, required=False, doc="where it was placed")
    SEEN = Port("seen", keys.PLACED, doc="the object as re-detected")
    inputs = (PLANE, HELD, PLACE_POINT)
    outputs = (SEEN,)
    resources = frozenset({"camera"})
    needs = ("perception",)

    def start(self) -> Job[Detection]:
        """Look for the object again."""
        return self.backends.perception.detect(self.params.label or self.read(self.HELD).object_name)

    def finish(self, value: Detection) -> Failure | None:
        """Check height and position."""
        plane, held = self.read(self.PLANE), self.read(self.HELD)
        self.write(self.SEEN, value)
        tol, z = self.params.tolerance, value.point.xyz[2]
        if not plane.height - tol <= z <= plane.height + held.object_height + tol:
            return Failure(FailureKind.POSTCONDITION, Code.NOT_PLACED,
                           f"'{value.label}' seen at z={z:.3f} m, not on the surface at {plane.height:.3f} m")
        if self.ports.has("place_point"):
            point = self.read(self.PLACE_POINT)
            dx, dy = value.point.xyz[0] - point.xyz[0], value.point.xyz[1] - point.xyz[1]
            if (dx * dx + dy * dy) ** 0.5 > self.params.max_offset:
                return Failure(FailureKind.POSTCONDITION, Code.NOT_PLACED,
                               f"'{value.label}' is {(dx * dx + dy * dy) ** 0.5:.3f} m from the place point")
        return None


@BEHAVIOURS.register("object_upright")
class ObjectUpright(Action):
    """Cluster the re-detected placed object and check it stands as tall as it was picked.

    A can that tipped over still rests on the table near its place point, which is all
    ``object_on_table`` sees; lying, a 12 cm can stands 6.6 cm tall.
    """

    @dataclass(frozen=True)
    class Params:
        min_ratio: float = param(0.7, doc="least cluster height / picked height (a partly hidden bottom "
                                 "reads lower)", min=0.0, max=1.0)

    SEEN = Port("seen", keys.PLACED, doc="the placed object as re-detected")
    HELD = Port("pick_result", keys.PICK_RESULT, doc="the object's height when it was picked")
    inputs = (SEEN, HELD)
    resources = frozenset({"camera"})
    needs = ("perception",)

    def start(self) -> Job[Cluster]:
        """Cluster the object where it was seen."""
        seen = self.read(self.SEEN)
        return self.backends.perception.pick_cloud(seen.label, seen.point)

    def finish(self, value: Cluster) -> Failure | None:
        """Compare its height with the picked height."""
        held = self.read(self.HELD)
        if held.object_height <= 0.0 or value.height >= self.params.min_ratio * held.object_height:
            return None
        return Failure(FailureKind.POSTCONDITION, Code.NOT_PLACED,
                       f"'{value.label}' stands {value.height:.3f} m tall, picked at {held.object_height:.3f} m: "
                       "it fell over")
