"""The ArmDriver and Gripper of the sim: tracking, cancel, blocked arm, velocity mode, efforts, gripper jobs."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.constants import NAMED_POSES
from frida_bt.backends.sim.world import SimConfig, SimWorld
from frida_bt.types import Code, FailureKind

from .conftest import joint_path

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def world():
    w = SimWorld(SimConfig(scene="empty", seed=0, camera_width=32, camera_height=24))
    yield w
    w.close()


@pytest.fixture
def arm(world):
    world.arm.reset(NAMED_POSES["table_stare"])
    world.gripper.reset()
    world.step(0.1)
    return world.arm


def test_a_trajectory_is_tracked_at_the_physics_rate_and_ends_settled(world, arm) -> None:
    goal = np.array(NAMED_POSES["front_stare"])
    traj = joint_path([np.array(arm.joints()), goal], 1.5)
    job = arm.execute(traj)
    worst = 0.0
    start = world.now
    while job.poll() is JobStatus.RUNNING:
        world.step(world.control_period)
        expected = np.array([np.interp(world.now - start, traj.times, traj.positions[:, i]) for i in range(6)])
        worst = max(worst, float(np.abs(expected - np.array(arm.joints())).max()))
    assert job.poll() is JobStatus.SUCCEEDED
    assert worst < 0.01
    assert np.abs(np.array(arm.joints()) - goal).max() < 0.01
    assert world.now - start == pytest.approx(1.5, abs=0.1)
    assert not arm.busy


def test_cancel_stops_the_arm_where_it_is(world, arm) -> None:
    goal = np.array(NAMED_POSES["front_stare"])
    job = arm.execute(joint_path([np.array(arm.joints()), goal], 2.0))
    world.step(0.8)
    job.cancel()
    assert job.poll() is JobStatus.CANCELED and job.failure.kind is FailureKind.CANCELED
    stopped = np.array(arm.joints())
    world.step(1.0)
    assert np.abs(np.array(arm.joints()) - stopped).max() < 0.02
    assert np.abs(stopped - goal).max() > 0.1


def test_a_trajectory_into_the_table_fails_as_a_collision_and_stops(world, arm) -> None:
    down = np.array(NAMED_POSES["table_stare"])
    down[1] += 2.2  # swing the upper arm forward and down: the TCP would end 11 cm under the top
    job = arm.execute(joint_path([np.array(arm.joints()), down], 1.5))
    status = job.poll()
    while status is JobStatus.RUNNING and world.now < 30:
        world.step(world.control_period)
        status = job.poll()
    assert status is JobStatus.FAILED
    assert (job.failure.kind, job.failure.code) == (FailureKind.EXECUTION, Code.COLLISION)
    assert not arm.busy
    assert any(c.endswith(":table") for c in world.oracle()["arm_collisions"])


def test_a_trajectory_that_starts_elsewhere_is_refused(world, arm) -> None:
    far = np.array(arm.joints()) + 0.3
    job = arm.execute(joint_path([far, far + 0.1], 1.0))
    assert job.poll() is JobStatus.FAILED and "starts 0.300 rad" in job.failure.message


def test_joint_velocities_move_until_stop(world, arm) -> None:
    before = np.array(arm.joints())
    arm.set_joint_velocities([0.0, 0.0, 0.0, 0.0, 0.0, 0.5])
    world.step(1.0)
    arm.stop()
    moved = np.array(arm.joints()) - before
    assert moved[5] == pytest.approx(0.5, abs=0.02) and np.abs(moved[:5]).max() < 0.01
    world.step(0.5)
    assert np.array(arm.joints())[5] == pytest.approx(before[5] + moved[5], abs=0.01)


def test_efforts_are_motor_torques_that_carry_gravity(world, arm) -> None:
    efforts = np.array(arm.efforts())
    assert efforts.shape == (6,)
    assert abs(efforts[1]) > 1.0  # the shoulder holds the arm up
    assert abs(efforts[0]) < 0.5  # joint1's axis is vertical: gravity needs no torque there


def test_gripper_close_and_open_finish_and_report_width(world, arm) -> None:
    close = world.gripper.close()
    while close.poll() is JobStatus.RUNNING:
        world.step(world.control_period)
    state = close.result()
    assert state.closed and not state.contact and state.width < 0.003
    opened = world.gripper.open()
    while opened.poll() is JobStatus.RUNNING:
        world.step(world.control_period)
    assert opened.result().width == pytest.approx(0.0869, abs=0.002) and not opened.result().closed


def test_tcp_is_link_eef_plus_the_grasp_offset_between_the_pads(world, arm) -> None:
    eef = world.frame_pose("link_eef").matrix()
    tcp = world.tcp_pose().matrix()
    np.testing.assert_allclose(np.linalg.inv(eef) @ tcp, np.array(
        [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.15], [0, 0, 0, 1]]), atol=1e-6)
    base = world.frame_pose("base_link").matrix()
    # FRIDA: link_base sits at (0.041, -0.004, 0.521) in base_link with yaw +90 deg.
    np.testing.assert_allclose(np.linalg.inv(base)[:3, 3], [0.041, -0.004, 0.521], atol=1e-9)


def test_pressing_on_the_table_shows_in_the_contact_force_and_the_efforts(world, arm, scripted) -> None:
    helper = scripted(world)
    above = helper.fk(np.array(arm.joints()))
    above[:3, :3] = np.diag([1.0, -1.0, -1.0])  # pointing down
    above[:3, 3] = (0.0, -0.45, 0.08)
    assert helper.move_pose(above, 2.0) is JobStatus.SUCCEEDED
    helper.close_gripper()
    world.step(0.3)
    free_force, free_efforts = world.tcp_force(), np.array(arm.efforts())
    assert free_force == 0.0
    # Descend like FRIDA's force-guarded descent: a fixed joint velocity for 2 cm/s straight down.
    q = np.array(arm.joints())
    below = above.copy()
    below[2, 3] -= 0.001
    qdot = (helper.ik(below, q) - q) / 0.001 * 0.02
    arm.set_joint_velocities(qdot)
    touched_at = None
    for _ in range(int(4.0 / world.control_period)):
        world.step(world.control_period)
        if touched_at is None and world.tcp_force() > 1.0:
            touched_at = world.tcp_pose().position[2]
    arm.stop()
    assert touched_at is not None
    # Fingertips end ~2.5 cm past the grasp frame: contact comes when they reach the table.
    assert touched_at == pytest.approx(world.table.top_z + 0.026, abs=0.006)
    assert world.tcp_force() > 5.0
    assert np.abs(np.array(arm.efforts()) - free_efforts)[1:5].max() > 1.0
