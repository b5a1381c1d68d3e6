"""Pour leaves: bring the held container over the bowl, then tilt, hold and right it.

FRIDA's pour_server tilts joint6 by 3 rad (clamped to +-0.99 pi, at least
1 rad) toward the bowl and never rights the container (the manager's 5 s
sleep was the hold); here the tilt, the hold on the injected clock and the
return upright are one Job, a container held from above is tilted about a
horizontal axis instead, and a failed pour fails the node (FRIDA ignored the
pour result).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from frida_bt.backends.base import Job
from frida_bt.behaviours import geometry as geo
from frida_bt.behaviours.base import BEHAVIOURS, Action, Port, param
from frida_bt.backends.jobs import ChainJob, WaitJob
from frida_bt.behaviours.motion import PLANNERS, PoseMove
from frida_bt.blackboard import keys
from frida_bt.constants import POUR_HEIGHT, POUR_TILT
from frida_bt.errors import BackendError
from frida_bt.types import Cluster, Code, FailureKind, MotionOptions, PickResult, Pose

JOINT6_LIMIT = 0.99 * math.pi
"""Joint6 range used for the tilt, rad (FRIDA's clamp)."""


@BEHAVIOURS.register("move_above_bowl")
class MoveAboveBowl(PoseMove):
    """Hold the container over the bowl's centroid, the grasp frame ``height`` above the rim (FRIDA's pour pose).

    The container's bottom is kept ``clearance`` above the rim even when the
    grasp is higher on it than ``height`` allows.
    """

    @dataclass(frozen=True)
    class Params:
        height: float = param(POUR_HEIGHT, doc="grasp frame above the bowl rim, m", min=0.0, max=0.5)
        clearance: float = param(0.03, doc="least gap between the container's bottom and the rim, m", min=0.0)
        planner: str = param("RRTConnect", doc="planner", choices=PLANNERS)
        allow: tuple[str, ...] = param((), doc="more scene ids the arm may touch")
        velocity: float = param(0.0, doc="velocity scaling 0..1 (0 = default)", min=0.0, max=1.0)

    inputs = (
        Port("bowl", keys.BOWL_CLUSTER, doc="the bowl's cluster"),
        Port("pick_result", keys.PICK_RESULT, doc="how the container is held"),
    )
    outputs = (Port("ee_target", keys.EE_TARGET, doc="the pour pose"),)

    def target(self) -> Pose:
        """Return the pour pose over the bowl's centroid."""
        bowl: Cluster = self.ports.get("bowl")  # type: ignore[assignment]
        held: PickResult = self.ports.get("pick_result")  # type: ignore[assignment]
        cx, cy, _ = bowl.centroid
        rim = float(bowl.points[:, 2].max())
        z = rim + max(self.params.height, held.object_pick_height + self.params.clearance)
        return Pose((cx, cy, z), held.pick_pose.orientation, held.pick_pose.frame)


@BEHAVIOURS.register("pour")
class Pour(Action):
    """Tilt the container toward the bowl, hold, and turn it upright again.

    A container held from the side (approach near horizontal) tilts by turning
    joint6 by ``tilt`` as FRIDA does.  One held from above would only spin
    about its own axis that way (measured in the sim: no particle left the
    cup), so it is tilted by ``pose_tilt`` about the grasp frame's horizontal
    x axis with a planned pose move instead.
    """

    @dataclass(frozen=True)
    class Params:
        tilt: float = param(POUR_TILT, doc="joint6 rotation for a side hold, rad", min=0.0, max=2 * math.pi)
        pose_tilt: float = param(2.2, doc="tilt about the grasp x axis for a top hold, rad", min=0.0, max=math.pi)
        min_tilt: float = param(1.0, doc="fail when the joint range allows less, rad", min=0.0)
        hold: float = param(2.0, doc="time tilted, s (injected clock)", min=0.0)
        velocity: float = param(0.5, doc="velocity scaling 0..1", min=0.0, max=1.0)

    inputs = (
        Port("ee_target", keys.EE_TARGET, doc="the pour pose the arm holds"),
        Port("bowl", keys.BOWL_CLUSTER, doc="the bowl's cluster"),
    )
    resources = frozenset({"arm"})
    needs = ("motion",)

    def start(self) -> Job[object]:
        """Chain tilt, hold, upright."""
        motion = self.backends["motion"]
        pose: Pose = self.ports.get("ee_target")  # type: ignore[assignment]
        bowl: Cluster = self.ports.get("bowl")  # type: ignore[assignment]
        toward = geo.add(bowl.centroid, geo.scale(pose.position, -1.0))
        options = MotionOptions(velocity=self.params.velocity)
        if abs(geo.axis_z(pose)[2]) < 0.5:
            upright = tuple(motion.joints())
            tilted = upright[:5] + (self._tilted_joint6(upright[5], pose, toward),)
            steps = [lambda: motion.move_joints(tilted, options), lambda: motion.move_joints(upright, options)]
        else:
            tilted_pose = self._tilted_pose(pose, toward)
            steps = [lambda: motion.move_to_pose(tilted_pose, options), lambda: motion.move_to_pose(pose, options)]
        hold = lambda: WaitJob("pour_hold", self.clock, self.params.hold)  # noqa: E731
        return ChainJob("pour", [steps[0], hold, steps[1]])

    def _tilted_joint6(self, q6: float, pose: Pose, toward: tuple[float, float, float]) -> float:
        """Return joint6 turned toward the bowl, clamped to the joint range."""
        # Turning by +theta about the approach axis a moves the container's top
        # (world up) toward a x up: tilt that way when the bowl lies on that side.
        side = geo.cross(geo.axis_z(pose), (0.0, 0.0, 1.0))
        sign = 1.0 if geo.dot(side, toward) >= 0.0 else -1.0
        target = max(-JOINT6_LIMIT, min(JOINT6_LIMIT, q6 + sign * self.params.tilt))
        if abs(target - q6) < self.params.min_tilt:
            raise BackendError(FailureKind.PLANNING, Code.PLAN_FAILED,
                               f"joint6 has only {abs(target - q6):.2f} rad left toward the bowl")
        return target

    def _tilted_pose(self, pose: Pose, toward: tuple[float, float, float]) -> Pose:
        """Return the pose tilted about its x axis, the way that turns the container's mouth toward the bowl."""
        half = self.params.pose_tilt / 2.0
        best = None
        for sign in (1.0, -1.0):
            q = geo.multiply(pose.orientation, (sign * math.sin(half), 0.0, 0.0, math.cos(half)))
            mouth = geo.rotate(q, (0.0, 0.0, -1.0))  # held from above: the mouth faces the hand (-z)
            score = geo.dot((mouth[0], mouth[1], 0.0), toward)
            if best is None or score > best[0] + 1e-9:
                best = (score, q)
        assert best is not None
        return Pose(pose.position, best[1], pose.frame)
