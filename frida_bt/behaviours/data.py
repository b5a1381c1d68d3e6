"""Data leaves: build the pick result, set a point from params, wait on the clock.

The pick result is written to the blackboard (``pick_result``) and returned
as a tree output, so place and pour receive it explicitly: FRIDA kept it in
manipulation_core's node state.
"""

from __future__ import annotations

from dataclasses import dataclass

from frida_bt.backends.base import Job
from frida_bt.behaviours.base import BEHAVIOURS, Action, Port, param
from frida_bt.backends.jobs import WaitJob, done
from frida_bt.blackboard import keys
from frida_bt.types import Failure, PickResult, Point, Pose

MIN_PICK_HEIGHT = 0.001
"""A successful pick never reports a zero pick height (FRIDA's place then guessed 0.10 m), metres."""


_PICK_RESULT = Port("pick_result", keys.PICK_RESULT, doc="what place and pour need")


@BEHAVIOURS.register("make_pick_result")
class MakePickResult(Action):
    """Build the PickResult of a cluster grasp: pose, score, grasp height above the object's lowest point."""

    TARGET = Port("target", keys.TARGET, doc="names the object")
    GRASP = Port("grasp", keys.GRASP, doc="the grasp that held")
    CLUSTER = Port("cluster", keys.CLUSTER, doc="the object's points")
    inputs = (TARGET, GRASP, CLUSTER)
    outputs = (_PICK_RESULT,)

    def start(self) -> Job[PickResult]:
        """Compute the result now."""
        target, grasp, cluster = self.read(self.TARGET), self.read(self.GRASP), self.read(self.CLUSTER)
        lowest = float(cluster.points[:, 2].min())
        height = max(grasp.pose.position[2] - lowest, MIN_PICK_HEIGHT)
        result = PickResult(target.label, grasp.pose, grasp.score, height, cluster.height)
        return done("make_pick_result", result)

    def finish(self, value: PickResult) -> Failure | None:
        """Write it."""
        self.write(_PICK_RESULT, value)
        return None


@BEHAVIOURS.register("make_flat_pick_result")
class MakeFlatPickResult(Action):
    """Build the PickResult of a flat (cutlery) grasp from the estimated pose."""

    @dataclass(frozen=True)
    class Params:
        label: str = param(doc="the object picked")
        pick_height: float = param(0.005, doc="grasp frame above the object's lowest point, m", min=MIN_PICK_HEIGHT)
        object_height: float = param(0.02, doc="object height, m", min=0.0)

    POSE = Port("pose", keys.FLAT_POSE, doc="the grasp pose used")
    inputs = (POSE,)
    outputs = (_PICK_RESULT,)

    def start(self) -> Job[PickResult]:
        """Compute the result now."""
        pose = self.read(self.POSE)
        p = self.params
        return done("make_flat_pick_result", PickResult(p.label, pose, 1.0, p.pick_height, p.object_height))

    def finish(self, value: PickResult) -> Failure | None:
        """Write it."""
        self.write(_PICK_RESULT, value)
        return None


HOLDS = {"top": (0.0, 1.0, 0.0, 0.0), "frontal": (0.5, 0.5, -0.5, 0.5)}
"""Assumed grasp-frame orientations (xyzw): top-down (FRIDA's place fallback), and frontal facing -y."""


@BEHAVIOURS.register("held_pick_result")
class HeldPickResult(Action):
    """Pass on the caller's pick result, or assume one for an object already in the hand.

    FRIDA's pour built a synthetic PickResult from TF when the object was
    already grasped; here it is an explicit, visible assumption with params.
    """

    @dataclass(frozen=True)
    class Params:
        label: str = param(doc="the object held")
        pick_height: float = param(0.10, doc="assumed grasp height above the object's lowest point, m",
                                   min=MIN_PICK_HEIGHT)
        object_height: float = param(0.12, doc="assumed object height, m", min=0.0)
        hold: str = param("top", doc="assumed grasp orientation", choices=tuple(HOLDS))

    GIVEN = Port("given", keys.PICK_RESULT, required=False, doc="the caller's pick result, if any")
    PICK_RESULT = Port("pick_result", keys.PICK_RESULT, doc="the pick result to use")
    inputs = (GIVEN,)
    outputs = (PICK_RESULT,)

    def start(self) -> Job[PickResult]:
        """Use the given result or build the assumed one."""
        if self.ports.has("given"):
            return done("held_pick_result", self.read(self.GIVEN))
        p = self.params
        pose = Pose((0.0, 0.0, 0.0), HOLDS[p.hold])
        return done("held_pick_result", PickResult(p.label, pose, 0.0, p.pick_height, p.object_height))

    def finish(self, value: PickResult) -> Failure | None:
        """Write it."""
        self.write(self.PICK_RESULT, value)
        return None


@BEHAVIOURS.register("set_point")
class SetPoint(Action):
    """Write a point given in params (e.g. a hand position from the caller)."""

    @dataclass(frozen=True)
    class Params:
        xyz: tuple[float, ...] = param(doc="x, y, z in link_base, m")

    POINT = Port("point", keys.HAND_POINT, doc="the point")
    outputs = (POINT,)

    def start(self) -> Job[Point]:
        """Validate and build the point."""
        if len(self.params.xyz) != 3:
            raise ValueError(f"set_point needs 3 coordinates, got {len(self.params.xyz)}")
        x, y, z = (float(v) for v in self.params.xyz)
        return done("set_point", Point((x, y, z)))

    def finish(self, value: Point) -> Failure | None:
        """Write it."""
        self.write(self.POINT, value)
        return None


@BEHAVIOURS.register("wait")
class Wait(Action):
    """Wait ``seconds`` on the injected clock (sim time in the sim), never sleeping."""

    @dataclass(frozen=True)
    class Params:
        seconds: float = param(doc="how long, s", min=0.0)

    def start(self) -> Job[None]:
        """Start the wait."""
        return WaitJob("wait", self.clock, self.params.seconds)
