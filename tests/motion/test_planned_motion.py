"""PlannedMotion's protocol on a kinematic driver: failure codes, scene edits, octomap, cancel."""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import poll_settled
from frida_bt.backends.jobs import StepJob
from frida_bt.constants import NAMED_POSES
from frida_bt.types import CollisionObject, FailureKind, MotionOptions, Pose, Trajectory

pytestmark = pytest.mark.sim

DOWN = (1.0, 0.0, 0.0, 0.0)


class KinematicArm:
    """An ArmDriver that jumps along the trajectory one sample per poll (no physics)."""

    def __init__(self, q: Sequence[float]) -> None:
        self.q = np.array(q, dtype=float)
        self.stopped = 0
        self.executed: list[Trajectory] = []

    def joints(self) -> tuple[float, ...]:
        return tuple(self.q)

    def efforts(self) -> tuple[float, ...]:
        return (0.0,) * 6

    def execute(self, trajectory: Trajectory) -> StepJob[None]:
        self.executed.append(trajectory)
        samples = iter(trajectory.positions)

        def step() -> object:
            nxt = next(samples, None)
            if nxt is None:
                return None
            self.q = np.array(nxt)
            return StepJob.PENDING

        return StepJob("execute", step, on_cancel=self.stop)

    def set_joint_velocities(self, qdot: Sequence[float]) -> None:
        pass

    def stop(self) -> None:
        self.stopped += 1


class CloudSource:
    """A FrameSource returning a fixed cloud."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = points

    def capture(self) -> object:
        return object()

    def point_cloud(self, frame: object) -> np.ndarray:
        return self.points


@pytest.fixture
def arm():
    return KinematicArm(NAMED_POSES["table_stare"])


@pytest.fixture
def motion(robot, arm):
    from frida_bt.backends.motion.planner import PlannedMotion
    from tests.motion.conftest import table_objects

    wall = np.random.default_rng(0).uniform([-0.3, -0.42, 0.0], [0.3, -0.40, 0.5], (4000, 3))
    return PlannedMotion(robot, arm, rng=np.random.default_rng(1), objects=table_objects(),
                         frames=CloudSource(wall))


def _finish(job, limit=20000):
    for _ in range(limit):
        if poll_settled(job) is not JobStatus.RUNNING:
            return job.poll()
    raise AssertionError("job did not finish")


def test_move_to_pose_reaches_the_target_link_pose(motion, robot, arm) -> None:
    for link in ("gripper_grasp_frame", "link_eef"):
        goal = Pose((-0.2, -0.35, 0.3), DOWN)
        assert _finish(motion.move_to_pose(goal, MotionOptions(target_link=link))) is JobStatus.SUCCEEDED
        np.testing.assert_allclose(robot.fk(arm.q, link)[:3, 3], goal.position, atol=1e-4)


def test_a_joint_goal_already_reached_does_not_move(motion, arm) -> None:
    job = motion.move_joints(np.array(NAMED_POSES["table_stare"]) + 0.005, MotionOptions())
    assert _finish(job) is JobStatus.SUCCEEDED and arm.executed == []


@pytest.mark.parametrize(("call", "code"), [
    (lambda m: m.move_to_pose(Pose((1.5, 0.0, 0.3), DOWN), MotionOptions()), "IK_FAILED"),
    (lambda m: m.move_to_pose(Pose((-0.2, -0.35, 0.3), DOWN), MotionOptions(planner_id="CHOMP")), "PLAN_FAILED"),
    (lambda m: m.move_joints([4.0, 0, 0, 0, 0, 0], MotionOptions()), "PLAN_FAILED"),
    (lambda m: m.move_joints([-np.pi / 2, 0, 0, 0, 0, 0], MotionOptions()), "COLLISION"),
])
def test_planning_failures_carry_their_codes(motion, arm, call, code) -> None:
    job = call(motion)
    assert _finish(job) is JobStatus.FAILED
    assert job.failure.kind is FailureKind.PLANNING and job.failure.code == code
    assert arm.executed == []


def test_unknown_planner_message_lists_the_known_ones(motion) -> None:
    job = motion.move_to_pose(Pose((-0.2, -0.35, 0.3), DOWN), MotionOptions(planner_id="CHOMP"))
    _finish(job)
    assert job.failure.message == "unknown planner_id 'CHOMP'; known: '', 'RRTConnect', 'cartesian'"


def test_cartesian_into_the_table_is_incomplete_unless_allowed(motion, arm) -> None:
    assert _finish(motion.move_to_pose(Pose((-0.2, -0.35, 0.15), DOWN), MotionOptions())) is JobStatus.SUCCEEDED
    into = Pose((-0.2, -0.35, -0.05), DOWN)
    job = motion.move_to_pose(into, MotionOptions(planner_id="cartesian"))
    assert _finish(job) is JobStatus.FAILED
    assert job.failure.code == "CARTESIAN_INCOMPLETE" and "collision at" in job.failure.message
    job = motion.move_to_pose(into, MotionOptions(planner_id="cartesian", allowed_contacts=("table",)))
    assert _finish(job) is JobStatus.SUCCEEDED


def test_octomap_update_blocks_and_clear_frees_a_configuration(motion, robot) -> None:
    from frida_bt.backends.motion.ik import IKSolver

    inside_wall = Pose((0.1, -0.41, 0.25), DOWN).matrix()  # the cloud's wall is at y = -0.41
    q = IKSolver(robot).solve(inside_wall, np.array(NAMED_POSES["table_stare"]), rng=np.random.default_rng(0),
                              valid=motion.checker.valid).q
    assert motion.checker.valid(q)
    assert _finish(motion.update_octomap()) is JobStatus.SUCCEEDED
    assert len(motion.scene.octomap) > 100
    assert not motion.checker.valid(q)
    assert any("octomap" in pair for pair in motion.checker.collisions(q))
    assert _finish(motion.clear_octomap()) is JobStatus.SUCCEEDED and len(motion.scene.octomap) == 0
    assert motion.checker.valid(q)


def test_scene_edits_and_their_preconditions(motion) -> None:
    box = CollisionObject("box", "box", Pose((0.3, -0.6, 0.05)), (0.1, 0.1, 0.1))
    assert motion.add_objects([box]).poll() is JobStatus.SUCCEEDED
    bad = motion.attach("ghost")
    assert bad.poll() is JobStatus.FAILED and bad.failure.kind is FailureKind.PRECONDITION
    assert "cannot attach 'ghost': not in the planning scene" in bad.failure.message
    assert motion.attached() == ()
    assert motion.attach("box").poll() is JobStatus.SUCCEEDED and "box" in motion.scene.attached
    assert motion.attached() == ("box",)  # what is_attached asks
    assert motion.detach("box").poll() is JobStatus.SUCCEEDED and "box" in motion.scene.objects
    assert motion.attached() == ()
    assert motion.remove_objects(["box"]).poll() is JobStatus.SUCCEEDED and "box" not in motion.scene.objects
    cone = motion.add_objects([CollisionObject("c", "cone", Pose((0, 0, 0)), (1.0,))])
    assert cone.poll() is JobStatus.FAILED and "unknown shape 'cone'" in cone.failure.message


def test_attach_and_detach_are_told_once_the_planning_scene_has_them(robot, arm) -> None:
    from frida_bt.backends.motion.planner import PlannedMotion

    told: list[tuple[str, str]] = []
    events = SimpleNamespace(attached=lambda i: told.append(("attached", i)),
                             detached=lambda i: told.append(("detached", i)))
    box = CollisionObject("box", "box", Pose((0.3, -0.6, 0.05)), (0.1, 0.1, 0.1))
    motion = PlannedMotion(robot, arm, rng=np.random.default_rng(1), objects=[box], events=events)
    assert motion.attach("ghost").poll() is JobStatus.FAILED and told == []  # a refused edit tells nothing
    assert motion.attach("box").poll() is JobStatus.SUCCEEDED and told == [("attached", "box")]
    assert motion.detach("box").poll() is JobStatus.SUCCEEDED and told[-1] == ("detached", "box")


def test_cancel_cancels_execution_and_stops_the_driver(motion, arm) -> None:
    job = motion.move_joints(NAMED_POSES["front_stare"], MotionOptions())
    for _ in range(5):
        job.poll()
    assert job.poll() is JobStatus.RUNNING
    job.cancel()
    assert job.poll() is JobStatus.CANCELED and arm.stopped >= 1


def test_planned_grasp_frame_path_is_recorded(robot, arm) -> None:
    from frida_bt.backends.motion.planner import PlannedMotion

    class Log:
        def __init__(self) -> None:
            self.calls: list = []

        def log_trajectory(self, entity: str, points: np.ndarray) -> None:
            self.calls.append((entity, np.asarray(points)))

    log = Log()
    motion = PlannedMotion(robot, arm, rng=np.random.default_rng(0), recorder=log)
    goal = Pose((-0.2, -0.35, 0.3), DOWN)
    assert _finish(motion.move_to_pose(goal, MotionOptions())) is JobStatus.SUCCEEDED
    entity, points = log.calls[-1]
    assert entity == "motion/planned" and points.shape[1] == 3
    np.testing.assert_allclose(points[0], robot.fk(NAMED_POSES["table_stare"])[:3, 3], atol=1e-9)


def _held_beside(robot, arm, neighbour_height: float):
    """A motion backend holding 'blob' (8 cm tall), grasped from above, with 'other_0' standing 2 mm
    beside it: their padded boxes overlap (a blob's far side, split off as a neighbour)."""
    from frida_bt.backends.motion.planner import PlannedMotion
    from tests.motion.conftest import table_objects

    blob = CollisionObject("blob", "box", Pose((-0.2, -0.45, 0.04)), (0.06, 0.06, 0.08))
    other = CollisionObject("other_0", "box", Pose((-0.158, -0.45, neighbour_height / 2)), (0.02, 0.02,
                                                                                              neighbour_height))
    motion = PlannedMotion(robot, arm, rng=np.random.default_rng(1), objects=[table_objects()[0], blob, other])
    grasp = Pose((-0.2, -0.45, 0.07), DOWN)
    free = MotionOptions(allowed_contacts=("table", "blob", "other_0"))
    assert _finish(motion.move_to_pose(grasp, free)) is JobStatus.SUCCEEDED
    assert motion.attach("blob").poll() is JobStatus.SUCCEEDED
    assert motion.checker.allowing(("table",)).collisions(arm.q) == [("other_0", "blob")]  # the start overlaps
    return motion


@pytest.mark.parametrize(("height", "lifts"), [(0.04, True), (0.12, False)])
def test_a_lift_rises_out_of_the_neighbour_its_held_object_overlaps_unless_the_neighbour_is_taller(
        robot, arm, height, lifts) -> None:
    motion = _held_beside(robot, arm, height)
    job = motion.move_to_pose(Pose((-0.2, -0.45, 0.17), DOWN),
                              MotionOptions(planner_id="cartesian", allowed_contacts=("table",)))
    assert _finish(job) is (JobStatus.SUCCEEDED if lifts else JobStatus.FAILED)
    if not lifts:  # rising, the held object's box would reach farther into the taller one
        assert job.failure.code == "CARTESIAN_INCOMPLETE" and "collision at" in job.failure.message


def test_a_held_object_moved_sideways_still_collides_with_the_neighbour_it_overlaps(robot, arm) -> None:
    motion = _held_beside(robot, arm, 0.04)
    job = motion.move_to_pose(Pose((-0.17, -0.45, 0.09), DOWN),
                              MotionOptions(planner_id="cartesian", allowed_contacts=("table",)))
    assert _finish(job) is JobStatus.FAILED and job.failure.code == "CARTESIAN_INCOMPLETE"
