"""The arm model: FK against pybullet, limits, frames, batched FK, convex hulls."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.constants import GRASP_FRAME_OFFSET, LINK_EEF

pytestmark = pytest.mark.sim


def test_fk_matches_pybullet_for_flange_and_grasp_frame(robot) -> None:
    import pybullet as p

    from frida_bt.backends.motion.robot_model import default_urdf

    urdf, _ = default_urdf()
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(urdf, useFixedBase=True, physicsClientId=client)
        names = {p.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
                 for j in range(p.getNumJoints(body, physicsClientId=client))}
        flange = next(j for j in range(p.getNumJoints(body, physicsClientId=client))
                      if p.getJointInfo(body, j, physicsClientId=client)[12].decode() == LINK_EEF)
        rng = np.random.default_rng(0)
        for _ in range(20):
            q = robot.random_configuration(rng)
            for i, v in enumerate(q):
                p.resetJointState(body, names[f"joint{i + 1}"], float(v), physicsClientId=client)
            pos, orn = p.getLinkState(body, flange, computeForwardKinematics=True, physicsClientId=client)[4:6]
            rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
            eef = robot.fk(q, "link_eef")
            grasp = robot.fk(q, "gripper_grasp_frame")
            assert np.abs(eef[:3, 3] - pos).max() < 1e-6
            assert np.abs(eef[:3, :3] - rot).max() < 1e-6
            assert np.abs(grasp[:3, 3] - (np.array(pos) + GRASP_FRAME_OFFSET * rot[:, 2])).max() < 1e-6
            assert np.abs(grasp[:3, :3] - rot).max() < 1e-6
    finally:
        p.disconnect(client)


def test_planning_limits_wrap_joints_1_4_6_and_keep_joint3(robot) -> None:
    lim = robot.limits
    assert robot.model.nq == 6
    np.testing.assert_allclose(lim.lower[[0, 3, 5]], -np.pi)
    np.testing.assert_allclose(lim.upper[[0, 3, 5]], np.pi)
    assert lim.lower[2] == pytest.approx(-3.927)  # below -pi: never wrapped
    assert lim.lower[1] == pytest.approx(-2.059) and lim.upper[4] == pytest.approx(np.pi)


def test_fk_batch_matches_pinocchio(robot) -> None:
    import pinocchio as pin

    rng = np.random.default_rng(1)
    qs = np.array([robot.random_configuration(rng) for _ in range(16)])
    batch = robot.fk_batch(qs)
    for k, q in enumerate(qs):
        pin.forwardKinematics(robot.model, robot.data, q)
        for i in range(6):
            np.testing.assert_allclose(batch[k, i], robot.data.oMi[i + 1].homogeneous, atol=1e-12)


def test_geometry_is_convex_hulls_and_unknown_link_is_named(robot) -> None:
    import coal

    assert all(isinstance(g.geometry, coal.ConvexBase) for g in robot.geometry.geometryObjects)
    with pytest.raises(ValueError, match="unknown target link 'tool0'; known: gripper_grasp_frame, link_eef"):
        robot.frame_id("tool0")


def test_named_poses_are_within_planning_limits(robot) -> None:
    from frida_bt.constants import NAMED_POSES

    for name, q in NAMED_POSES.items():
        assert robot.limits.contains(np.array(q), 1e-9), name
