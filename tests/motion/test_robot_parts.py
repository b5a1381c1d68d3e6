"""What the arm's model leaves out: the hand's extent (HAND_BOX) and the base it stands on (fixed parts)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from frida_bt.constants import HAND_BOX, NAMED_POSES
from frida_bt.types import CollisionObject, Pose

pytestmark = pytest.mark.sim

HAND_LINKS = ("link6", "xarm_gripper_base_link", "knuckle", "finger")


def test_hand_box_bounds_the_urdf_gripper_and_link6_in_the_grasp_frame(robot) -> None:
    q = np.array(NAMED_POSES["table_stare"])
    q[5] += 0.7  # any posture: the hand is rigid in the grasp frame (the fingers open)
    data, geometry = robot.model.createData(), pin.GeometryData(robot.geometry)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, robot.geometry, geometry)
    to_grasp = np.linalg.inv(robot.fk(q))
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for i, g in enumerate(robot.geometry.geometryObjects):
        if not any(k in g.name for k in HAND_LINKS):
            continue
        world = geometry.oMg[i].homogeneous
        pts = np.asarray(g.geometry.points())
        local = (to_grasp @ world @ np.c_[pts, np.ones(len(pts))].T).T[:, :3]
        lo, hi = np.minimum(lo, local.min(axis=0)), np.maximum(hi, local.max(axis=0))
    box = np.array(HAND_BOX)
    assert (box[:, 0] <= lo + 1e-3).all() and (box[:, 1] >= hi - 1e-3).all()
    assert (box[:, 0] >= lo - 0.01).all() and (box[:, 1] <= hi + 0.01).all()  # and not much larger


def test_fixed_parts_survive_every_remove() -> None:
    from frida_bt.backends.motion.scene import PlanningScene

    base = CollisionObject("mobile_base", "box", Pose((0.0, 0.1, -0.27)), (0.3, 0.36, 0.49))
    cup = CollisionObject("cup", "cylinder", Pose((0.0, -0.5, 0.05)), (0.04, 0.1))
    scene = PlanningScene(fixed=(base,))
    scene.add([cup])
    scene.remove(None)
    assert list(scene.objects) == ["mobile_base"]
    scene.remove(["mobile_base"], include_attached=True)
    assert list(scene.objects) == ["mobile_base"]


def test_the_sim_plans_around_the_mobile_base(robot) -> None:
    from frida_bt.backends.motion.collision import CollisionChecker
    from frida_bt.backends.motion.scene import PlanningScene
    from frida_bt.backends.sim.furniture import mobile_base_object

    with_base = CollisionChecker(robot, PlanningScene(fixed=(mobile_base_object(),)))
    arm_only = CollisionChecker(robot, PlanningScene())
    folded = np.array(NAMED_POSES["table_stare"])
    folded[1], folded[2] = 1.0, -0.59  # shoulder forward, elbow back: the hand down beside the column
    assert with_base.valid(np.array(NAMED_POSES["table_stare"]))
    assert arm_only.valid(folded) and not with_base.valid(folded)
    assert ("xarm_gripper_base_link_0", "mobile_base") in with_base.collisions(folded)
