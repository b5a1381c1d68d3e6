"""Joints 1, 4, 6 beyond the +-pi planning limits: straight lines cross pi, plans start beyond it."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.constants import NAMED_POSES
from frida_bt.types import MotionOptions, Pose

from tests.motion.test_planned_motion import KinematicArm, _finish

pytestmark = pytest.mark.sim

# wrist above the table, joint4 0.12 rad short of pi; the line below moves the TCP 1.8 cm while
# joint4 goes to pi + 0.12 (before the fix: "joint jump at 60% of the line", fraction 0.4)
Q_BELOW_PI = np.array([-np.pi / 2, -0.6, -1.0, np.pi - 0.12, 0.6, 0.3])


def test_cartesian_line_across_joint4_pi_completes_with_continuous_joints(robot, checker, rng) -> None:
    from frida_bt.backends.motion.cartesian import cartesian_path
    from frida_bt.backends.motion.ik import IKSolver

    beyond = Q_BELOW_PI.copy()
    beyond[3] = np.pi + 0.12
    target = robot.fk(beyond)
    line = cartesian_path(IKSolver(robot), checker, Q_BELOW_PI, target, rng=rng, target_link="gripper_grasp_frame")
    assert line.fraction == 1.0 and line.reason == ""
    np.testing.assert_array_equal(line.path[0], Q_BELOW_PI)
    assert np.abs(np.diff(line.path, axis=0)).max() < 0.1  # no 2 pi wrap anywhere
    assert line.path[-1, 3] == pytest.approx(np.pi + 0.12, abs=0.01)  # beyond pi, not wrapped to -3.02
    np.testing.assert_allclose(robot.fk(line.path[-1]), target, atol=3e-4)
    assert robot.real_limits.contains(line.path[-1]) and not robot.limits.contains(line.path[-1])
    with checker.within(robot.real_limits):
        assert checker.path_valid(line.path, 0.002)


def test_a_plan_from_joint4_beyond_pi_leaves_from_the_start_and_is_collision_free(robot, checker, rng) -> None:
    from frida_bt.backends.motion.ik import IKSolver
    from frida_bt.backends.motion.ompl_planner import OMPLPlanner
    from frida_bt.backends.motion.pipeline import plan_joint_path
    from frida_bt.bench.plan import make_queries

    planner = OMPLPlanner(robot, checker, resolution=0.02)
    planned = 0
    for q0, q1 in make_queries(robot, IKSolver(robot), checker, rng, 12):
        if q0[3] > 0:
            continue
        start = q0.copy()
        start[3] += 2 * np.pi  # the same arm pose, as the arm is after a line that crossed pi
        assert start[3] > np.pi and not checker.motion_valid(q0, q1, 0.02)
        res = plan_joint_path(planner, checker, start, q1, rng=rng, planning_time=2.0, attempts=2)
        np.testing.assert_array_equal(res.path[0], start)
        np.testing.assert_array_equal(res.path[-1], q1)
        assert robot.real_limits.contains(res.path.min(axis=0)) and robot.real_limits.contains(res.path.max(axis=0))
        with checker.within(robot.real_limits):
            assert checker.path_valid(res.path, 0.002)  # 10x finer than planning checked
        planned += 1
    assert planned >= 3
    assert checker.limits is robot.limits  # the widening ends with the query


def test_planned_motion_from_joint4_3_3_executes_without_a_jump(robot) -> None:
    from frida_bt.backends.motion.planner import PlannedMotion
    from tests.motion.conftest import table_objects

    start = np.array(NAMED_POSES["table_stare"], dtype=float)
    start[3] = 3.3
    arm = KinematicArm(start)
    motion = PlannedMotion(robot, arm, rng=np.random.default_rng(1), objects=table_objects())
    goal = NAMED_POSES["nav_pose"]
    assert _finish(motion.move_joints(goal, MotionOptions())) is JobStatus.SUCCEEDED
    traj = arm.executed[0]
    np.testing.assert_allclose(traj.positions[0], start, atol=1e-9)  # not clipped to pi
    assert np.abs(np.diff(traj.positions, axis=0)).max() < 0.05  # continuous at dt = 10 ms
    np.testing.assert_allclose(arm.q, goal, atol=1e-6)
    with motion.checker.within(robot.real_limits):
        assert motion.checker.path_valid(traj.positions, 0.005)


def test_a_pose_goal_from_joint4_beyond_pi_takes_the_near_equivalent(robot) -> None:
    from frida_bt.backends.motion.planner import PlannedMotion
    from tests.motion.conftest import table_objects

    arm = KinematicArm(Q_BELOW_PI + np.array([0, 0, 0, 0.24, 0, 0]))  # joint4 = pi + 0.12
    motion = PlannedMotion(robot, arm, rng=np.random.default_rng(1), objects=table_objects())
    target = robot.fk(Q_BELOW_PI)
    assert _finish(motion.move_to_pose(Pose.from_matrix(target), MotionOptions())) is JobStatus.SUCCEEDED
    traj = arm.executed[0]
    assert traj.positions[0, 3] == pytest.approx(np.pi + 0.12, abs=1e-9)
    assert np.abs(np.diff(traj.positions, axis=0)).max() < 0.05
    assert abs(arm.q[3] - (np.pi + 0.12)) < 0.35  # back across pi by 0.24 rad, not a 6 rad turn
    np.testing.assert_allclose(robot.fk(arm.q)[:3, 3], target[:3, 3], atol=1e-3)
