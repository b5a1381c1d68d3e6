"""Pour leaves: rank ways to hold the container over the bowl, go there, tilt about the lip, hold, right it.

FRIDA's pour_server put the grasp frame over the bowl's centroid and turned
joint6 by 3 rad (clamped to +-0.99 pi) toward the bowl, never righting the
container (the manager's 5 s sleep was the hold), and ignored the result.
Here ``pour_plans`` derives, from the grasp and the container's measured
radius and height, poses that put the container's *lip* over the bowl's
opening for several turns of the hold about the vertical and both lip sides
(a tree's ``try_each`` takes the first the arm reaches); ``pour`` tilts about
that lip in straight segments (the lip stays over the bowl while the mouth
turns down), holds on the injected clock and rights the container the same
way; a failed pour fails the node.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any
from dataclasses import dataclass

from frida_bt.backends.base import Job
from frida_bt.behaviours import pour_geometry as pg
from frida_bt.behaviours.base import BEHAVIOURS, Action, Port, param
from frida_bt.backends.jobs import ChainJob, WaitJob, done
from frida_bt.behaviours.motion import PoseMove, StraightMoveParams
from frida_bt.blackboard import keys
from frida_bt.types import Failure, MotionOptions, Pose, PourPlan

DEFAULT_YAWS = (0.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0)
"""Turns of the hold about the vertical tried for the pour pose, deg (smallest first: least wrist travel)."""


@BEHAVIOURS.register("pour_plans")
class PourPlans(Action):
    """Rank the ways to hold the container with its lip over the bowl (FRIDA's pour pose, lip-placed).

    The container's radius, height and place in the hand come from its cluster
    before the grasp (``container``) and the pick result's grasp; without a
    cluster (held from the start) it is assumed centred under the grasp frame
    with ``radius``.  The bowl's centre and rim come from its fitted cylinder.
    """

    @dataclass(frozen=True)
    class Params:
        yaws: tuple[float, ...] = param(DEFAULT_YAWS, doc="turns of the hold about the vertical, deg, in order")
        clearance: float = param(0.04, doc="gap between the upright container's bottom and the rim, m", min=0.0,
                                 max=0.3)
        lip_offset: float = param(0.0, doc="lip past the bowl centre toward the pour direction, m", min=-0.1,
                                  max=0.1)
        radius: float = param(0.036, doc="container radius when there is no cluster, m", min=0.005, max=0.2)

    BOWL = Port("bowl", keys.BOWL_CLUSTER, doc="the bowl's cluster")
    HELD = Port("pick_result", keys.PICK_RESULT, doc="how the container is held")
    CONTAINER = Port("container", keys.CLUSTER, required=False, doc="the container's cluster before the grasp")
    PLANS = Port("pour_plans", keys.POUR_PLANS, doc="ranked pour plans, best first")
    inputs = (BOWL, HELD, CONTAINER)
    outputs = (PLANS,)

    def start(self) -> Job[tuple[PourPlan, ...]]:
        """Derive the plans now (geometry only)."""
        held, bowl = self.read(self.HELD), self.read(self.BOWL)
        p = self.params
        if self.ports.has("container"):
            cup = pg.cylinder_of(self.read(self.CONTAINER))
        else:
            cup = pg.held_cylinder(held, p.radius)
        yaws = tuple(math.radians(y) for y in p.yaws)
        plans = pg.pour_plans(held.pick_pose, cup, pg.cylinder_of(bowl), yaws, clearance=p.clearance,
                              lip_offset=p.lip_offset)
        return done("pour_plans", plans)

    def finish(self, value: tuple[PourPlan, ...]) -> Failure | None:
        """Write them."""
        self.write(self.PLANS, value)
        return None


@BEHAVIOURS.register("move_above_bowl")
class MoveAboveBowl(PoseMove):
    """Carry the container upright to the pour plan's pose, its lip over the bowl.

    With the cartesian planner the carry is straight lines through the higher
    of the start and goal heights: up, across, down.  Orientations along the way
    differ from the pick's only by a turn about the vertical, so the container
    stays upright; a free joint-space plan (RRTConnect) may tip it on the way
    (measured in the sim: one carry of 25 s spilled all 20 particles before the
    pour), so a planned carry takes ``max_tilt``.
    """

    Params = StraightMoveParams  # max_tilt: a planned carry keeps the held container's up within it

    PLAN = Port("plan", keys.POUR_PLAN, doc="the pour plan being tried")
    START = Port("start", keys.EE_TARGET, required=False, doc="where the arm was last sent (the lift)")
    inputs = (PLAN, START)
    outputs = (Port("ee_target", keys.EE_TARGET, doc="the upright pour pose"),)

    def target(self) -> Pose:
        """Return the plan's upright pose."""
        return self.read(self.PLAN).upright

    def start(self) -> Job[object]:
        """Chain the moves through the waypoints (PoseMove.finish records the target)."""
        motion = self.backends.motion
        self._target = self.target()
        options = self.options()
        waypoints = [self._target]
        if self.params.planner == "cartesian" and self.ports.has("start"):
            waypoints = _carry(self.read(self.START), self._target)
        return ChainJob("move_above_bowl", [functools.partial(motion.move_to_pose, w, options) for w in waypoints])


def _carry(start: Pose, goal: Pose) -> list[Pose]:
    """Return the waypoints up (or across first), across at the higher height, down to ``goal``."""
    top = max(start.position[2], goal.position[2])
    points = [Pose((start.position[0], start.position[1], top), start.orientation, start.frame),
              Pose((goal.position[0], goal.position[1], top), goal.orientation, goal.frame), goal]
    out: list[Pose] = []
    last = start.position
    for w in points:  # drop legs shorter than 1 mm; the last leg always ends exactly at the goal
        if math.dist(w.position, last) > 1e-3:
            out.append(w)
            last = w.position
    if out and math.dist(out[-1].position, goal.position) <= 1e-3:
        out[-1] = goal
    return out or [goal]


@BEHAVIOURS.register("pour")
class Pour(Action):
    """Tilt the container about its lip by ``tilt``, hold, and turn it upright again.

    Each way is ``steps`` straight cartesian segments: a straight segment turns
    about the grasp frame, so one segment would swing the lip off the bowl by
    the chord's sagitta (about 3 cm for a 126 deg tilt); three keep it within
    3 mm.  ``velocity`` sets how fast the mouth turns.
    """

    @dataclass(frozen=True)
    class Params:
        # Degrees, as every angle a tree writes (turn, max_tilt, angle); the default is 2.2 rad exactly.
        tilt: float = param(math.degrees(2.2), doc="tilt about the lip, deg (FRIDA turned joint6 by POUR_TILT)",
                            min=math.degrees(0.3), max=180.0)
        steps: int = param(3, doc="straight segments each way", min=1, max=12)
        hold: float = param(2.0, doc="time tilted, s (injected clock)", min=0.0)
        velocity: float = param(0.3, doc="velocity scaling 0..1", min=0.0, max=1.0)

    PLAN = Port("plan", keys.POUR_PLAN, doc="the pour plan the arm holds")
    inputs = (PLAN,)
    resources = frozenset({"arm"})
    needs = ("motion",)

    def start(self) -> Job[object]:
        """Chain the tilt segments, the hold and the segments back upright."""
        motion = self.backends.motion
        plan = self.read(self.PLAN)
        p = self.params
        options = MotionOptions(velocity=p.velocity, planner_id="cartesian")
        tilt = math.radians(p.tilt)
        angles = [tilt * k / p.steps for k in range(1, p.steps + 1)]
        angles += [tilt * k / p.steps for k in range(p.steps - 1, -1, -1)]
        poses = [pg.tilted(plan, a) for a in angles]
        moves: list[Callable[[], Job[Any]]] = [functools.partial(motion.move_to_pose, pose, options) for pose in poses]
        hold = functools.partial(WaitJob, "pour_hold", self.clock, p.hold)
        return ChainJob("pour", [*moves[:p.steps], hold, *moves[p.steps:]])
