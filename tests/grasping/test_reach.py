"""The grasp reach check and the wrist turn over the ArmReach Protocol (any motion backend)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from frida_bt.backends.grasping.reach import REACH_MAX_JUMP, REACH_RESTARTS, ik_reach


@dataclass
class _Answer:
    success: bool
    q: np.ndarray


class _Arm:
    """An ArmReach whose IK answers from a table keyed by the pose's x (canned: the Protocol is under test)."""

    def __init__(self, answers: dict[float, _Answer]) -> None:
        self.answers, self.calls = answers, []

    def planning_joints(self) -> np.ndarray:
        return np.zeros(6)

    def scene_ids(self) -> tuple[str, ...]:
        return ("table", "bottle", "can", "other_shelf")

    def quick_ik(self, pose, seed, *, rng, restarts, allowed):
        self.calls.append((round(float(pose[0, 3]), 3), restarts, allowed))
        return self.answers.get(round(float(pose[0, 3]), 3), _Answer(False, seed))


def _pose(x: float) -> np.ndarray:
    pose = np.eye(4)
    pose[0, 3] = x  # approach +z: the pre-grasp has the same x
    return pose


def test_reach_is_one_where_pre_grasp_and_grasp_both_solve_without_a_wrist_flip() -> None:
    near, flip = np.zeros(6), np.full(6, REACH_MAX_JUMP + 0.5)
    arm = _Arm({0.1: _Answer(True, near), 0.2: _Answer(True, near), 0.3: _Answer(False, near)})
    assert ik_reach(arm, np.random.default_rng(0))(np.stack([_pose(0.1), _pose(0.3)])).tolist() == [1.0, 0.0]
    # the table stays a collision; every other object on it may touch (the one grasped is among them)
    assert {c[2] for c in arm.calls} == {("bottle", "can")} and {c[1] for c in arm.calls} == {REACH_RESTARTS}
    jumping = _Arm({0.1: _Answer(True, near)})
    answers = iter([_Answer(True, near), _Answer(True, flip)])
    jumping.quick_ik = lambda pose, seed, **kw: next(answers)  # type: ignore[method-assign]
    assert ik_reach(jumping, np.random.default_rng(0))(_pose(0.1)[None]).tolist() == [0.0]


@pytest.mark.sim
def test_planned_motion_is_an_arm_reach_and_its_checks_leave_the_shared_checker_alone() -> None:
    from frida_bt.backends.motion.planner import PlannedMotion
    from frida_bt.backends.sim.bundle import robot_model
    from frida_bt.constants import NAMED_POSES
    from tests.motion.conftest import table_objects
    from tests.motion.test_planned_motion import KinematicArm

    robot = robot_model()
    motion = PlannedMotion(robot, KinematicArm(NAMED_POSES["table_stare"]), rng=np.random.default_rng(0),
                           objects=table_objects())
    down = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])  # the fingers in the table
    assert not motion.checker.valid(down)
    ik_reach(motion, np.random.default_rng(0))(robot.fk(down)[None])
    assert motion.checker.allowed == frozenset() and not motion.checker.valid(down)
