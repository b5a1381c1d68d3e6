"""The carrying constraint: a planned move holding an attached object keeps what the hand holds upright."""

from __future__ import annotations

import math

import numpy as np
import pytest

from frida_bt.constants import NAMED_POSES
from frida_bt.types import CollisionObject, MotionOptions, Pose
from tests.motion.test_planned_motion import DOWN, KinematicArm, _finish

pytestmark = pytest.mark.sim


def _carry_over_the_wall(robot, max_tilt: float | None, attach: bool = True) -> float:
    """Return the largest tilt (deg) of the approach axis from straight down on a move across the wall."""
    from frida_bt.backends.motion.planner import PlannedMotion
    from tests.motion.conftest import table_objects

    arm = KinematicArm(NAMED_POSES["table_stare"])
    motion = PlannedMotion(robot, arm, rng=np.random.default_rng(1), objects=table_objects())
    assert _finish(motion.move_to_pose(Pose((-0.2, -0.35, 0.25), DOWN), MotionOptions())).name == "SUCCEEDED"
    if attach:
        below = tuple(robot.fk(arm.q)[:3, 3] - (0.0, 0.0, 0.04))
        motion.add_objects([CollisionObject("box", "box", Pose(below), (0.03, 0.03, 0.05))]).poll()
        motion.attach("box").poll()
    arm.executed.clear()
    job = motion.move_to_pose(Pose((0.2, -0.35, 0.25), DOWN), MotionOptions(max_tilt=max_tilt))
    assert _finish(job, 100000).name == "SUCCEEDED"
    qs = np.vstack([t.positions for t in arm.executed])
    down = np.array([robot.fk(q)[:3, 2] @ (0.0, 0.0, -1.0) for q in qs])
    return math.degrees(math.acos(min(1.0, float(down.min()))))


def test_a_carried_object_keeps_the_approach_axis_within_the_limit(robot) -> None:
    # the free plan around the wall swings the hand 24.7 deg; limited to 15 deg it stays within
    assert _carry_over_the_wall(robot, None) > 20.0
    assert _carry_over_the_wall(robot, math.radians(15.0)) <= 15.0 + 0.5


def test_the_limit_applies_only_while_something_is_attached(robot) -> None:
    # empty-handed, the same plan as without a limit (17.6 deg), over the limit
    free = _carry_over_the_wall(robot, None, attach=False)
    assert _carry_over_the_wall(robot, math.radians(15.0), attach=False) == free > 15.0


def test_tilt_limit_judges_the_held_up_direction_not_the_approach_axis(robot) -> None:
    from frida_bt.backends.motion.tilt import TiltLimit

    q = np.array(NAMED_POSES["table_stare"], dtype=float)  # approach nearly horizontal (-y)
    limit = TiltLimit.from_start(robot, q, math.radians(10.0))
    tipped = q.copy()
    tipped[4] += math.radians(20.0)  # joint 5 tips the hand about an axis normal to its approach
    rolled = q.copy()
    rolled[5] += math.radians(20.0)  # joint 6 rolls about the horizontal approach: a side-held can tips
    slewed = q.copy()
    slewed[0] += 1.0  # joint 1 turns the whole arm about the vertical: nothing held tips
    assert limit.ok_batch(np.array([q, tipped, rolled, slewed])).tolist() == [True, False, False, True]
