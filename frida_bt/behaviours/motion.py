"""Arm motion leaves: named poses, grasp approach and descent, lift, guarded descent, place, hand.

Each pose move derives a ``gripper_grasp_frame`` target from its inputs,
starts one ``Motion.move_to_pose`` Job and, on success, writes the target to
``ee_target`` so the next relative move (lift, ease-off) starts from where the
arm was sent: data flow on the blackboard, never state hidden in a node.
The ~0.09-0.15 m link_eef offset is the motion backend's business: targets
here are always of the grasp frame (the seed's "descends through the table" trap).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from frida_bt.backends.base import Job
from frida_bt.behaviours import geometry as geo
from frida_bt.behaviours.base import BEHAVIOURS, Action, Port, param
from frida_bt.blackboard import keys
from frida_bt.constants import APPROACH_DISTANCE, GUARDED_DESCENT_SPEED, HAND_OFFSET, NAMED_POSES, SAFETY_HEIGHT
from frida_bt.types import Code, DescentResult, Failure, FailureKind, MotionOptions
from frida_bt.types import Pose

ARM = frozenset({"arm"})
PLANNERS = ("RRTConnect", "cartesian")


@dataclass(frozen=True)
class SpeedParams:
    """The Params of every arm move: how fast."""

    velocity: float | None = param(None, doc="velocity scaling 0..1 (absent: the motion backend's default)",
                                   min=0.01, max=1.0)


@dataclass(frozen=True)
class MoveParams(SpeedParams):
    """The Params of every pose move (:class:`PoseMove`): planner, extra contacts, speed, carried tilt."""

    planner: str = param("RRTConnect", doc="planner", choices=PLANNERS)
    allow: tuple[str, ...] = param((), doc="more scene ids the arm may touch, e.g. [table] when lifting off it")
    max_tilt: float | None = param(None, doc="planned moves holding an attached object: keep its up within this "
                                   "of up on the whole path, deg (absent: free)", min=1.0, max=90.0)


@dataclass(frozen=True)
class StraightMoveParams(MoveParams):
    """:class:`MoveParams` of a move that goes in a straight line unless told otherwise."""

    planner: str = param("cartesian", doc="planner", choices=PLANNERS)


@BEHAVIOURS.register("move_joints")
class MoveJoints(Action):
    """Move to a named pose (NAMED_POSES) or to explicit joint values."""

    @dataclass(frozen=True)
    class Params(SpeedParams):
        pose: str = param("", doc="a NAMED_POSES name; '' to use joints", choices=("",) + tuple(NAMED_POSES))
        joints: tuple[float, ...] = param((), doc="joint1..joint6 target, rad (when pose is '')")

    resources = ARM
    needs = ("motion",)
    safe_stop_step = True  # the way back to a named pose, e.g. nav_pose after a failure

    def start(self) -> Job[object]:
        """Resolve the target and start the move."""
        p = self.params
        target = NAMED_POSES[p.pose] if p.pose else tuple(p.joints)
        if len(target) != 6:
            raise ValueError(f"move_joints needs a named pose or 6 joint values, got {len(target)}")
        return self.backends.motion.move_joints(target, MotionOptions(velocity=p.velocity))


class PoseMove(Action):
    """A move of gripper_grasp_frame to a pose derived from inputs; writes ``ee_target``."""

    Params: ClassVar[type[MoveParams]] = MoveParams
    resources = ARM
    needs = ("motion",)

    def target(self) -> Pose:
        """Return the gripper_grasp_frame target."""
        raise NotImplementedError

    def allowed(self) -> tuple[str, ...]:
        """Return scene object ids the arm may touch on the way."""
        return ()

    def options(self) -> MotionOptions:
        """Return the move's options from the params (planner, velocity, allow, max_tilt) and ``allowed``."""
        p: MoveParams = self.params
        return MotionOptions(velocity=p.velocity, planner_id=p.planner, allowed_contacts=self.allowed() + p.allow,
                             max_tilt=None if p.max_tilt is None else math.radians(p.max_tilt))

    def start(self) -> Job[object]:
        """Derive the target and start the move."""
        self._target = self.target()
        return self.backends.motion.move_to_pose(self._target, self.options())

    def finish(self, value: object) -> Failure | None:
        """Record where the arm was sent."""
        self.write(_EE_OUT, self._target)
        return None


_EE_OUT = Port("ee_target", keys.EE_TARGET, doc="the commanded grasp-frame pose")
_TARGET_OPT = Port("target", keys.TARGET, required=False, doc="the object the gripper may touch")


class _GraspMove(PoseMove):
    GRASP = Port("grasp", keys.GRASP, doc="the grasp being tried")
    inputs = (GRASP, _TARGET_OPT)
    outputs = (_EE_OUT,)

    def target(self) -> Pose:
        """Return the grasp pose moved ``offset`` back against the approach direction."""
        grasp = self.read(self.GRASP)
        back = geo.scale(geo.normalised(grasp.approach), -self.params.offset)
        return Pose(geo.add(grasp.pose.position, back), grasp.pose.orientation, grasp.pose.frame)

    def allowed(self) -> tuple[str, ...]:
        """Return the target's id: the fingers touch it when grasping (FRIDA's touch links)."""
        if not self.ports.has("target"):
            return ()
        return (self.read(_TARGET_OPT).label,)


@BEHAVIOURS.register("approach")
class Approach(_GraspMove):
    """Go to the pre-grasp: the grasp pose backed off ``offset`` along its approach axis."""

    @dataclass(frozen=True)
    class Params(MoveParams):
        offset: float = param(APPROACH_DISTANCE, doc="stand-off along the approach axis, m", min=0.0, max=0.5)


@BEHAVIOURS.register("move_to_grasp")
class MoveToGrasp(_GraspMove):
    """Descend onto the grasp pose, by default in a straight line."""

    @dataclass(frozen=True)
    class Params(StraightMoveParams):
        offset: float = param(0.0, doc="stop this far short along the approach axis, m", min=0.0, max=0.5)


@BEHAVIOURS.register("move_above")
class MoveAbove(PoseMove):
    """Go to a pose backed off ``offset`` along its own approach axis (cutlery pre-grasp)."""

    @dataclass(frozen=True)
    class Params(MoveParams):
        offset: float = param(0.15, doc="stand-off along the pose's approach axis, m", min=0.0, max=0.5)
        turn: float = param(0.0, doc="turn about the approach axis, deg (180: the symmetric grasp)",
                            min=-180.0, max=180.0)

    POSE = Port("pose", keys.FLAT_POSE, doc="the grasp pose to stand off from")
    inputs = (POSE,)
    outputs = (_EE_OUT,)

    def target(self) -> Pose:
        """Return the (turned) pose backed off along its approach axis."""
        pose = self.read(self.POSE)
        return geo.offset_along_approach(geo.turned(pose, math.radians(self.params.turn)), self.params.offset)


@BEHAVIOURS.register("lift")
class Lift(PoseMove):
    """Move straight up by ``height`` from the last commanded pose, orientation kept."""

    @dataclass(frozen=True)
    class Params(StraightMoveParams):
        height: float = param(SAFETY_HEIGHT, doc="rise, m", min=0.0, max=0.5)
        allow_held: bool = param(False, doc="the fingers may touch the pick result's object (retreat after a place)")

    START = Port("ee_target", keys.EE_TARGET, doc="where the arm was last sent")
    HELD = Port("held", keys.PICK_RESULT, required=False, doc="names the object allow_held lets the fingers touch")
    inputs = (START, HELD)
    outputs = (_EE_OUT,)

    def allowed(self) -> tuple[str, ...]:
        """Return the just-released object when ``allow_held``: the open fingers still surround it."""
        if not (self.params.allow_held and self.ports.has("held")):
            return ()
        held = self.read(self.HELD)
        return (held.object_name,)

    def target(self) -> Pose:
        """Return the last commanded pose raised by ``height``."""
        start = self.read(self.START)
        return geo.raised(start, self.params.height)


@BEHAVIOURS.register("move_to_place")
class MoveToPlace(PoseMove):
    """Bring the held object over the place point: grasp frame at the pick height (+above), pick orientation."""

    @dataclass(frozen=True)
    class Params(MoveParams):
        above: float = param(0.0, doc="extra height over the resting pose, m", min=0.0, max=0.5)
        clearance: float = param(0.01, doc="gap left under the object at above=0, m", min=0.0, max=0.1)

    PLACE_POINT = Port("place_point", keys.PLACE_POINT, doc="the point on the surface")
    HELD = Port("pick_result", keys.PICK_RESULT, doc="how the object is held")
    inputs = (PLACE_POINT, HELD)
    outputs = (_EE_OUT,)

    def target(self) -> Pose:
        """Return the pose that rests the held object ``clearance`` (+ ``above``) over the point."""
        point, held = self.read(self.PLACE_POINT), self.read(self.HELD)
        rise = held.object_pick_height + self.params.clearance + self.params.above
        return Pose(geo.add(point.xyz, (0.0, 0.0, rise)), held.pick_pose.orientation, point.frame)


@BEHAVIOURS.register("guarded_descent")
class GuardedDescent(Action):
    """Descend straight down at ``speed`` until contact (force-guarded) or ``max_distance``.

    With ``beyond_expected`` (a set-down) the descent also stops that far below where the
    held object was expected to touch, from the place point and how it is held: a can
    that touches on one edge pivots in the fingers without loading the arm enough to
    trip the detector, and pushing on until it does put the can's top into the palm.
    """

    @dataclass(frozen=True)
    class Params:
        speed: float = param(GUARDED_DESCENT_SPEED, doc="descent speed, m/s", min=0.001, max=0.1)
        max_distance: float = param(0.15, doc="give up after this descent, m", min=0.0, max=0.5)
        require_contact: bool = param(True, doc="fail with NO_CONTACT when nothing was touched")
        beyond_expected: float = param(0.0, doc="stop this far below the expected touch of the held object "
                                       "(needs place_point and pick_result), m; 0 = max_distance alone",
                                       min=0.0, max=0.1)

    START = Port("ee_target", keys.EE_TARGET, doc="where the descent starts")
    PLACE_POINT = Port("place_point", keys.PLACE_POINT, required=False, doc="the surface point the held object goes to")
    HELD = Port("held", keys.PICK_RESULT, required=False, doc="how high above its bottom the object is held")
    DESCENT = Port("descent", keys.DESCENT, doc="how far it went")
    inputs = (START, PLACE_POINT, HELD)
    outputs = (DESCENT, _EE_OUT)
    resources = ARM
    needs = ("motion",)

    def distance(self) -> float:
        """Return the descent's limit: ``max_distance``, or less for a set-down (``beyond_expected``)."""
        p: GuardedDescent.Params = self.params
        if p.beyond_expected <= 0.0 or not (self.ports.has("place_point") and self.ports.has("held")):
            return p.max_distance
        start, point, held = self.read(self.START), self.read(self.PLACE_POINT), self.read(self.HELD)
        gap = start.position[2] - (point.xyz[2] + held.object_pick_height)
        return min(p.max_distance, max(gap, 0.0) + p.beyond_expected)

    def start(self) -> Job[DescentResult]:
        """Start the descent."""
        return self.backends.motion.guarded_descent(self.params.speed, self.distance())

    def finish(self, value: DescentResult) -> Failure | None:
        """Write the result and the pose reached; no contact fails when required."""
        self.write(self.DESCENT, value)
        self.write(_EE_OUT, geo.raised(self.read(self.START), -value.descended))
        if self.params.require_contact and not value.contact:
            return Failure(FailureKind.EXECUTION, Code.NO_CONTACT,
                           f"no contact after {value.descended:.3f} m of descent")
        return None


@BEHAVIOURS.register("go_to_hand")
class GoToHand(PoseMove):
    """Offer the gripper to a hand: stand off ``offset`` from it, approach horizontal toward it.

    ``angle`` turns the stand-off about the vertical through the hand, from
    the side facing the robot; a selector of several angles is FRIDA's
    "first reachable wins".
    """

    @dataclass(frozen=True)
    class Params(MoveParams):
        offset: float = param(HAND_OFFSET, doc="stand-off from the hand point, m", min=0.0, max=0.5)
        angle: float = param(0.0, doc="stand-off direction about the vertical, deg from the robot side",
                             min=-180.0, max=180.0)

    HAND = Port("hand_point", keys.HAND_POINT, doc="the hand, in link_base")
    inputs = (HAND,)
    outputs = (_EE_OUT,)

    def target(self) -> Pose:
        """Return the stand-off pose facing the hand."""
        hand = self.read(self.HAND)
        x, y, _ = hand.xyz
        toward_robot = geo.normalised((-x, -y, 0.0))
        a = math.radians(self.params.angle)
        c, s = math.cos(a), math.sin(a)
        side = (c * toward_robot[0] - s * toward_robot[1], s * toward_robot[0] + c * toward_robot[1], 0.0)
        position = geo.add(hand.xyz, geo.scale(side, self.params.offset))
        return Pose(position, geo.facing(geo.scale(side, -1.0)), hand.frame)
