"""PlannedMotion: the ``Motion`` backend (FRIDA's motion_planning_server) over an ArmDriver.

Composes the model, IK, the planning scene and collision checker, OMPL, the
cartesian mover, ruckig timing and the guarded descent.  Its protocol is what
a ROS 2 backend would implement over MoveToPose / MoveJoints: the request
fields are ``MotionOptions`` and an absent (None) field means FRIDA's default (velocity and
acceleration scaling 0.15, planning time 0.5 s, 5 attempts, tolerances
0.01 m / 0.05 rad).

Every move is one :class:`StepJob`: its first poll reads the measured joints
and starts planning and timing in the compute worker (``jobs.COMPUTE``); the
poll after the plan is ready starts the driver's execution, and later polls,
one per tick, poll the driver's job.  A cancel drops the plan or cancels the
driver's job, and stops the arm.  Scene edits apply at once and return
finished jobs, except while a compute Job runs (a plan, or a grasp search's
reach check, reads the scene): then they apply on the first poll after it
(scene_edits.py: the edits are their own concern, mixed in).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import pinocchio as pin

from frida_bt.backends.base import ArmDriver, FrameSource, Job, TaskEvents
from frida_bt.backends.jobs import StepJob
from frida_bt.backends.motion.cartesian import cartesian_path
from frida_bt.backends.motion.collision import CollisionChecker
from frida_bt.backends.motion.execution import MoveJob, TickClock
from frida_bt.backends.motion.guarded_descent import DescentConfig, GuardedDescent
from frida_bt.backends.motion.ik import IKOptions, IKResult, IKSolver
from frida_bt.backends.motion.ompl_planner import OMPLPlanner
from frida_bt.backends.motion.pipeline import plan_joint_path
from frida_bt.backends.motion.robot_model import RobotModel, unwrap_near
from frida_bt.backends.motion.ruckig_timing import TimingLimits, time_dense_path, time_joint_path
from frida_bt.backends.motion.scene import PlanningScene
from frida_bt.backends.motion.scene_edits import SceneEdits
from frida_bt.backends.motion.tilt import TiltLimit
from frida_bt.constants import PICK_ACCELERATION, PICK_VELOCITY
from frida_bt.errors import BackendError
from frida_bt.types import Code, CollisionObject, DescentResult, FailureKind, MotionOptions, Pose, Trajectory

IK_UNREACHABLE = ("no collision-free IK for {link} at {pose} within {pos:.3f} m / {rot:.3f} rad "
                  "(best {ep:.3f} m / {eo:.3f} rad); the pose may be out of reach or blocked")
CARTESIAN_SHORT = "straight line reached {fraction:.0%} < {minimum:.0%} ({reason})"
T = TypeVar("T")

UNKNOWN_PLANNER = "unknown planner_id '{planner}'; known: '', 'RRTConnect', 'cartesian'"


@dataclass(frozen=True)
class MotionConfig:
    """Defaults of :class:`PlannedMotion` (FRIDA's motion_planning_server defaults where it had them).

    Attributes:
        velocity: joint velocity scaling when a request gives none.
        acceleration: joint acceleration scaling when a request gives none.
        planning_time: seconds per attempt when a request gives none.
        planning_attempts: attempts when a request gives none.
        tolerance_position: pose goal tolerance, metres.
        tolerance_orientation: pose goal tolerance, rad.
        joint_tolerance: a joint goal this close (max abs, rad) succeeds without moving.
        resolution: collision-check resolution along edges, rad.
        smoothing_budget: states the shortcutting of a planned path may collision-check.
        padding: growth of scene primitives, metres.
        octomap_resolution: voxel edge, metres.
        tcp_velocity: grasp-frame speed limit, m/s.
        tcp_acceleration: grasp-frame acceleration limit, m/s^2.
        dt: trajectory sample period, seconds.
    """

    velocity: float = 0.15
    acceleration: float = 0.15
    planning_time: float = 0.5
    planning_attempts: int = 5
    tolerance_position: float = 0.01
    tolerance_orientation: float = 0.05
    joint_tolerance: float = 0.01
    resolution: float = 0.02
    smoothing_budget: int = 400
    padding: float = 0.005
    octomap_resolution: float = 0.02
    tcp_velocity: float = PICK_VELOCITY
    tcp_acceleration: float = PICK_ACCELERATION
    dt: float = 0.01


class PlannedMotion(SceneEdits):
    """The Motion backend: plan with pinocchio/coal/OMPL, time with ruckig, execute on ``driver``.

    Args:
        model: the arm model.
        driver: executes trajectories and velocity commands (the sim arm, or a real driver).
        rng: every random choice (IK restarts, OMPL seeds, smoothing) comes from here.
        frames: camera for ``update_octomap`` (optional).
        now: sim-clock seconds (the guarded descent's time base); default counts driver polls.
        objects: initial scene objects (the table).
        fixed: robot parts beyond the arm's model that no remove_objects takes away.
        config: defaults and tuning.
        descent: guarded-descent tuning.
        recorder: optional recorder (``log_trajectory``): planned grasp-frame paths go to
            ``motion/planned``.
        events: told of each attach and detach once the planning scene has it (the sim's oracle).
    """

    def __init__(self, model: RobotModel, driver: ArmDriver, *, rng: np.random.Generator,
                 frames: FrameSource | None = None, now: Callable[[], float] | None = None,
                 objects: Sequence[CollisionObject] = (), fixed: Sequence[CollisionObject] = (),
                 config: MotionConfig | None = None, descent: DescentConfig | None = None,
                 recorder: Any = None, events: TaskEvents | None = None) -> None:
        self.model, self.driver, self.rng, self.frames = model, driver, rng, frames
        self.events = events
        self.config = config or MotionConfig()
        self.descent_config = descent or DescentConfig()
        self._now = now if now is not None else TickClock().now
        self.scene = PlanningScene(self.config.padding, self.config.octomap_resolution, fixed)
        self.scene.add(objects)
        self.checker = CollisionChecker(model, self.scene)
        """The checker with no contacts allowed; a query takes ``checker.allowing(its allowed set)``."""
        self.ik = IKSolver(model)
        self.planner = OMPLPlanner(model, self.checker, resolution=self.config.resolution)
        # joint 6 frame -> grasp frame origin, for recording TCP paths from batched FK
        q0 = np.zeros(6)
        self._tcp_offset = np.linalg.inv(model.fk_batch(q0[None])[0, 5]) @ model.fk(q0)[:, 3]
        self.recorder = recorder
        self.last_plan: Any = None
        """The last PlannedPath / CartesianPath (for recording and tests)."""

    # ------------------------------------------------------------------ state

    def joints(self) -> tuple[float, ...]:
        """Current arm joints joint1..joint6, rad."""
        return tuple(float(v) for v in self.driver.joints())

    def stop(self) -> None:
        """Hold the arm where it is."""
        self.driver.stop()

    # ------------------------------------------------------------------ reach (grasping.reach.ArmReach)

    def planning_joints(self) -> np.ndarray:
        """The measured joints, rad, clipped to the planning limits (IK answers within them)."""
        return self.model.limits.clip(np.asarray(self.driver.joints(), dtype=float))

    def scene_ids(self) -> tuple[str, ...]:
        """The ids of the objects in the planning scene."""
        return tuple(self.scene.objects)

    def quick_ik(self, pose: np.ndarray, seed: np.ndarray, *, rng: np.random.Generator, restarts: int,
                 allowed: Sequence[str] | None) -> IKResult:
        """IK of the grasp frame at ``pose`` from ``seed``; collision-free with ``allowed`` contacts ignored,
        or unchecked when ``allowed`` is None (for ranking grasps: few restarts, the caller's generator)."""
        valid = None if allowed is None else self.checker.allowing(allowed).valid
        return self.ik.solve(pose, seed, rng=rng, valid=valid, options=IKOptions(restarts=restarts))

    # ------------------------------------------------------------------ moves

    def move_joints(self, target: Sequence[float], options: MotionOptions) -> Job[Trajectory]:
        """Plan (straight segment or RRTConnect) to a joint goal and execute it."""
        return self._move("move_joints", lambda q: self.plan_joints(target, options, q))

    def move_to_pose(self, pose: Pose, options: MotionOptions) -> Job[Trajectory]:
        """Plan to a pose of ``options.target_link`` (RRTConnect or a cartesian line) and execute it."""
        return self._move("move_to_pose", lambda q: self.plan_pose(pose, options, q))

    def plan_joints(self, target: Sequence[float], options: MotionOptions,
                    start: np.ndarray | None = None) -> Trajectory:
        """Return the timed trajectory to a joint goal from ``start`` (default: the measured joints); no execution.

        Raises:
            BackendError: PLANNING failures (PLAN_FAILED, COLLISION).
        """
        goal = np.asarray(target, dtype=float)
        if goal.shape != (6,) or not self.model.limits.contains(goal, 1e-6):
            raise BackendError(FailureKind.PLANNING, Code.PLAN_FAILED,
                               f"joint goal {np.round(goal, 3).tolist()} is outside the planning limits")
        return self._plan_to(self._measured() if start is None else start, goal, options)

    def _plan_to(self, q: np.ndarray, goal: np.ndarray, options: MotionOptions) -> Trajectory:
        """Plan and time from ``q`` (measured, within the real limits) to ``goal``."""
        if float(np.abs(goal - q).max()) < self.config.joint_tolerance:
            return Trajectory(np.zeros(1), q[None].copy(), np.zeros((1, 6)))
        planned = plan_joint_path(
            self.planner, self.checker.allowing(options.allowed_contacts), q, goal, rng=self.rng,
            planning_time=_given(options.planning_time, self.config.planning_time),
            attempts=_given(options.planning_attempts, self.config.planning_attempts),
            smoothing_budget=self.config.smoothing_budget)
        self.last_plan = planned
        return time_joint_path(self.model, planned.path, self._limits(options), self.config.dt)

    def plan_pose(self, pose: Pose, options: MotionOptions, start: np.ndarray | None = None) -> Trajectory:
        """Return the timed trajectory to a pose goal from ``start`` (default: the measured joints); no execution.

        Raises:
            BackendError: PLANNING failures (IK_FAILED, PLAN_FAILED, CARTESIAN_INCOMPLETE, COLLISION).
        """
        link = options.target_link or "gripper_grasp_frame"
        try:
            self.model.frame_id(link)
        except ValueError as e:  # a leaf's target_link param: a typed fault that names the known links
            raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR, str(e)) from None
        if pose.frame != "link_base":
            raise BackendError(FailureKind.PLANNING, Code.PLAN_FAILED,
                               f"pose is in frame '{pose.frame}'; this backend takes link_base poses")
        target = pose.matrix()
        q = self._measured() if start is None else start
        if options.planner_id == "cartesian":
            return self._cartesian(q, target, link, options)
        if options.planner_id not in ("", "RRTConnect"):
            raise BackendError(FailureKind.PLANNING, Code.PLAN_FAILED, UNKNOWN_PLANNER.format(planner=options.planner_id))
        checker = self.checker.allowing(options.allowed_contacts)
        with checker.keeping(self._tilt_limit(q, options)):  # _plan_to takes the same checker, tilt kept
            goal = self._ik(target, q, link, options, checker)
            if not self.model.limits.contains(q):
                # the arm is beyond +-pi (after a line across pi); IK answers within +-pi, and the
                # equivalent nearest the arm is the shorter move (from within +-pi nothing changes)
                near = unwrap_near(goal, q)
                goal = near if self.model.real_limits.contains(near) else goal
            return self._plan_to(q, goal, options)

    def _tilt_limit(self, q: np.ndarray, options: MotionOptions) -> TiltLimit | None:
        """Return the orientation limit of a move carrying an attached object, if the caller asks.

        Without an attached object a swing of the hand holds nothing that could pivot, and the
        free path is the likelier to exist, so the limit applies only while something is held.
        """
        if options.max_tilt is None or not self.scene.attached:
            return None
        return TiltLimit.from_start(self.model, q, options.max_tilt)

    def _measured(self) -> np.ndarray:
        """The driver's joints, rad, within the real limits (not the +-pi planning ones: clipping
        joint4 = 3.3 to pi would make the trajectory start 0.16 rad from the arm)."""
        return self.model.real_limits.clip(np.asarray(self.driver.joints(), dtype=float))

    def _ik(self, target: np.ndarray, seed: np.ndarray, link: str, options: MotionOptions,
            checker: CollisionChecker) -> np.ndarray:
        tol_p = _given(options.tolerance_position, self.config.tolerance_position)
        tol_o = _given(options.tolerance_orientation, self.config.tolerance_orientation)
        result = self.ik.solve(target, seed, rng=self.rng, target_link=link, valid=checker.valid)
        if result.success or (result.position_error <= tol_p and result.orientation_error <= tol_o
                              and checker.valid(result.q)):
            return result.q
        raise BackendError(FailureKind.PLANNING, Code.IK_FAILED, IK_UNREACHABLE.format(
            link=link, pose=np.round(target[:3, 3], 3).tolist(), pos=tol_p, rot=tol_o,
            ep=result.position_error, eo=result.orientation_error))

    def _cartesian(self, q: np.ndarray, target: np.ndarray, link: str, options: MotionOptions) -> Trajectory:
        checker = self.checker.allowing(options.allowed_contacts)
        if self.scene.attached and rises(self.model.fk(q, link), target, self.config.padding):
            # a lift: what the held object's primitive already overlaps, rising cannot deepen
            checker = checker.allowing((*checker.allowed, *checker.rising_contacts(q)))
        line = cartesian_path(self.ik, checker, q, target, rng=self.rng, target_link=link,
                              resolution=self.config.resolution)
        self.last_plan = line
        if line.fraction < options.min_fraction:
            raise BackendError(FailureKind.PLANNING, Code.CARTESIAN_INCOMPLETE, CARTESIAN_SHORT.format(
                fraction=line.fraction, minimum=options.min_fraction, reason=line.reason or "complete"))
        return time_dense_path(self.model, line.path, self._limits(options), self.config.dt)

    def _limits(self, options: MotionOptions) -> TimingLimits:
        return TimingLimits.scaled(self.model, _given(options.velocity, self.config.velocity),
                                   _given(options.acceleration, self.config.acceleration),
                                   self.config.tcp_velocity, self.config.tcp_acceleration)

    def _move(self, name: str, plan: Callable[[np.ndarray], Trajectory]) -> StepJob[Trajectory]:
        def plan_and_record(q: np.ndarray) -> Trajectory:
            trajectory = plan(q)
            if self.recorder is not None and len(trajectory.times) > 1:
                tcp = self.model.fk_batch(trajectory.positions[::5])[:, 5] @ self._tcp_offset
                self.recorder.log_trajectory("motion/planned", tcp[:, :3])
            return trajectory

        return MoveJob(name, plan_and_record, self.driver, snapshot=self._measured).job

    def guarded_descent(self, speed: float, max_distance: float) -> Job[DescentResult]:
        """Descend the grasp frame at ``speed`` m/s until contact or ``max_distance`` metres."""
        return GuardedDescent(self.model, self.driver, self._now, speed, max_distance, self.descent_config).job()


RISE_TURN = 0.03
"""Rad: the most a straight rise may turn the hand; a held object's far end 15 cm off moves by under
the planning scene's 5 mm padding."""


def rises(start: np.ndarray, target: np.ndarray, drift: float) -> bool:
    """Whether the line from ``start`` to ``target`` (4x4 poses) goes up, moving at most ``drift`` metres
    sideways and turning at most RISE_TURN (a lift from the commanded grasp pose, from where the arm is)."""
    move = target[:3, 3] - start[:3, 3]
    turn = float(np.linalg.norm(pin.log3(start[:3, :3].T @ target[:3, :3])))
    return bool(move[2] > 0.0 and math.hypot(move[0], move[1]) <= drift and turn <= RISE_TURN)


def _given(value: T | None, default: T) -> T:
    """A request field, or the backend's default when the request leaves it out (None)."""
    return default if value is None else value

