"""PlannedMotion executing in physics: limits, no collisions, cancel, guarded descent."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import poll_settled
from frida_bt.constants import NAMED_POSES
from frida_bt.types import CollisionObject, MotionOptions, Pose

pytestmark = pytest.mark.sim

DOWN = (1.0, 0.0, 0.0, 0.0)
FAST = MotionOptions(velocity=0.5, acceleration=0.5)


@pytest.fixture
def world():
    from frida_bt.backends.sim.world import SimConfig, SimWorld

    w = SimWorld(SimConfig(seed=0))
    yield w
    w.close()


@pytest.fixture
def motion(world, robot):
    from frida_bt.backends.motion.planner import PlannedMotion

    t = world.table
    objects = [CollisionObject("table", "box", Pose((t.centre[0], t.centre[1], t.top_z - 0.025)),
                               (t.size[0], t.size[1], 0.05))]
    objects += [CollisionObject(n, o.shape, o.pose(), o.dimensions) for n, o in world.objects.items()]
    return PlannedMotion(robot, world.arm, rng=np.random.default_rng(0), objects=objects, now=lambda: world.now)


def _run(world, job, log=None, limit=4000):
    for _ in range(limit):
        if poll_settled(job) is not JobStatus.RUNNING:
            return job.poll()
        world.step(world.control_period)
        if log is not None:
            log.append((np.array(world.arm.joints()), np.array(world.arm.velocities())))
    raise AssertionError(f"{job.name} still running after {limit} ticks")


def test_executed_motions_stay_within_limits_and_touch_nothing(world, motion, robot) -> None:
    log: list = []
    assert _run(world, motion.move_joints(NAMED_POSES["front_stare"], FAST), log) is JobStatus.SUCCEEDED
    can = world.objects["can"]
    above = np.array(can.pose().position) + [0.0, 0.0, can.dimensions[1] / 2 + 0.10]
    job = motion.move_to_pose(Pose(tuple(above), DOWN), FAST)
    assert _run(world, job, log) is JobStatus.SUCCEEDED
    np.testing.assert_allclose(world.tcp_pose().position, above, atol=2e-3)
    q = np.array([j for j, _ in log])
    qd = np.array([v for _, v in log])
    assert np.all(q >= robot.limits.lower - 0.01) and np.all(q <= robot.limits.upper + 0.01)
    assert np.abs(qd).max(axis=0).max() <= 0.5 * 3.14 * 1.2  # scaled limit, 20 % tracking margin
    assert world.oracle()["arm_collisions"] == []
    assert world.oracle()["knocked_over"] == []


def test_cartesian_descent_reaches_the_pregrasp_line_end(world, motion) -> None:
    assert _run(world, motion.move_joints(NAMED_POSES["front_stare"], FAST)) is JobStatus.SUCCEEDED
    start = np.array([-0.05, -0.47, 0.25])
    assert _run(world, motion.move_to_pose(Pose(tuple(start), DOWN), FAST)) is JobStatus.SUCCEEDED
    end = start - [0.0, 0.0, 0.12]
    job = motion.move_to_pose(Pose(tuple(end), DOWN), MotionOptions(planner_id="cartesian"))
    assert _run(world, job) is JobStatus.SUCCEEDED
    np.testing.assert_allclose(world.tcp_pose().position, end, atol=2e-3)
    assert world.oracle()["arm_collisions"] == []


def test_cancel_stops_the_arm_where_it_is(world, motion) -> None:
    job = motion.move_joints(NAMED_POSES["look_side_stare"], FAST)
    for _ in range(40):
        poll_settled(job)
        world.step(world.control_period)
    assert job.poll() is JobStatus.RUNNING
    moving = np.abs(world.arm.velocities()).max()
    assert moving > 0.05
    job.cancel()
    assert job.poll() is JobStatus.CANCELED and job.failure.code == "CANCELED"
    world.step(0.5)
    held = np.array(world.arm.joints())
    world.step(0.5)
    assert np.abs(np.array(world.arm.joints()) - held).max() < 0.005
    assert np.abs(world.arm.velocities()).max() < 0.01


def test_guarded_descent_stops_on_the_table(world, motion) -> None:
    assert _run(world, motion.move_joints(NAMED_POSES["front_stare"], FAST)) is JobStatus.SUCCEEDED
    assert _run(world, motion.move_to_pose(Pose((-0.05, -0.47, 0.10), DOWN), FAST)) is JobStatus.SUCCEEDED
    job = motion.guarded_descent(0.02, 0.2)
    assert _run(world, job) is JobStatus.SUCCEEDED
    result = job.result()
    assert result.contact
    # The fingertips reach ~2.5 cm below the grasp frame: contact is judged within a few mm of that.
    assert 0.0 < result.contact_z < 0.04
    assert result.descended == pytest.approx(0.10 - result.contact_z, abs=2e-3)
    z = world.tcp_pose().position[2]
    world.step(0.5)
    assert abs(world.tcp_pose().position[2] - z) < 0.002  # stopped, not pressing on


def test_guarded_descent_in_free_air_does_not_trip(world, motion) -> None:
    assert _run(world, motion.move_joints(NAMED_POSES["front_stare"], FAST)) is JobStatus.SUCCEEDED
    assert _run(world, motion.move_to_pose(Pose((-0.05, -0.47, 0.30), DOWN), FAST)) is JobStatus.SUCCEEDED
    job = motion.guarded_descent(0.02, 0.08)
    assert _run(world, job) is JobStatus.SUCCEEDED
    result = job.result()
    assert not result.contact
    assert result.descended == pytest.approx(0.08, abs=0.004)
