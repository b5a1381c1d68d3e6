"""The seams between behaviours and the robot: backend Protocols and Job.

Behaviours call only these Protocols; concrete backends (sim, fake, later
ROS 2) implement them without inheriting.  Every call that on the robot is a
ROS action or service returns a :class:`Job`, which behaviours poll from
``update()`` and cancel from ``terminate()``.  A Job never raises from
``poll()``: a fault becomes ``FAILED`` with a :class:`~frida_bt.types.Failure`.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from typing import Any, Protocol, TypeVar, runtime_checkable

from frida_bt.types import (
    Cluster,
    CollisionObject,
    DescentResult,
    Detection,
    Failure,
    Grasp,
    GripperState,
    MotionOptions,
    PlaceRequest,
    PlaneCloud,
    Point,
    Pose,
    RGBDFrame,
    Trajectory,
)

T = TypeVar("T")
T_co = TypeVar("T_co", covariant=True)


class JobStatus(enum.Enum):
    """Where a Job is in its life."""

    RUNNING = "RUNNING"
    SUCCEEDED = "SUCCEEDED"
    FAILED = "FAILED"
    CANCELED = "CANCELED"


@runtime_checkable
class Job(Protocol[T_co]):
    """A cancellable piece of backend work: an action goal, a service call, a computation."""

    name: str

    def poll(self) -> JobStatus:
        """Advance if needed and return the status; never blocks for long, never raises."""
        ...

    def result(self) -> T_co:
        """Return the value of a SUCCEEDED job (RuntimeError otherwise)."""
        ...

    @property
    def failure(self) -> Failure | None:
        """The failure of a FAILED or CANCELED job, else None."""
        ...

    def cancel(self) -> None:
        """Stop the work (stop the arm, drop the goal); idempotent."""
        ...


# --------------------------------------------------------------------------- task backends


class Perception(Protocol):
    """FRIDA's DetectionHandler + perception_3d + flat_grasp_estimator."""

    def detect(self, label: str) -> Job[Detection]:
        """Find ``label``; the point is in link_base.  Fails with OBJECT_NOT_FOUND."""
        ...

    def pick_cloud(self, label: str, point: Point) -> Job[Cluster]:
        """Cluster the object at ``point`` from a fresh cloud.  Fails with NO_CLUSTER."""
        ...

    def place_cloud(self, request: PlaceRequest) -> Job[PlaneCloud]:
        """Return the support-plane cloud for placing.  Fails with NO_PLANE."""
        ...

    def flat_grasp(self, label: str, samples: int) -> Job[Pose]:
        """Average ``samples`` flat-object grasp estimates (cutlery).  Fails NOT_ELONGATED etc."""
        ...

    def rim_grasp(self, label: str, samples: int) -> Job[Pose]:
        """Estimate a grasp on a bowl's rim, averaged over ``samples`` frames."""
        ...


class Grasping(Protocol):
    """FRIDA's gpd_service: ranked grasps of a cluster."""

    def grasps(self, cluster: Cluster, config: str, max_candidates: int) -> Job[tuple[Grasp, ...]]:
        """Return grasps sorted by score, best first.  ``config``: 'top', 'frontal', 'shelf'."""
        ...


class Placing(Protocol):
    """FRIDA's heatmap_place_service and fix_position_to_plane."""

    def place_points(self, plane: PlaneCloud, request: PlaceRequest, max_candidates: int) -> Job[tuple[Point, ...]]:
        """Return ranked place points on ``plane``, best first.  Fails with NO_PLACE_POINT."""
        ...

    def snap_to_plane(self, point: Point, plane: PlaneCloud) -> Job[Point]:
        """Move ``point`` onto the plane (z from the plane under it)."""
        ...


class Motion(Protocol):
    """FRIDA's motion_planning_server: MoveToPose, MoveJoints, the collision scene."""

    def joints(self) -> tuple[float, ...]:
        """Current arm joint positions joint1..joint6, rad."""
        ...

    def move_joints(self, target: Sequence[float], options: MotionOptions) -> Job[Trajectory]:
        """Plan and execute to a joint target; the job's value is the executed trajectory."""
        ...

    def move_to_pose(self, pose: Pose, options: MotionOptions) -> Job[Trajectory]:
        """Plan (OMPL, or a straight line when planner_id='cartesian') and execute."""
        ...

    def guarded_descent(self, speed: float, max_distance: float) -> Job[DescentResult]:
        """Move the TCP straight down at ``speed`` until contact or ``max_distance``."""
        ...

    def add_objects(self, objects: Sequence[CollisionObject]) -> Job[None]:
        """Add (or replace by id) collision objects."""
        ...

    def remove_objects(self, ids: Sequence[str] | None, include_attached: bool = False) -> Job[None]:
        """Remove the named objects, or all when ``ids`` is None."""
        ...

    def attach(self, object_id: str, link: str = "gripper_grasp_frame") -> Job[None]:
        """Attach a scene object to the gripper so planning carries it."""
        ...

    def detach(self, object_id: str) -> Job[None]:
        """Detach an attached object and leave it in the scene where it is."""
        ...

    def attached(self) -> tuple[str, ...]:
        """Ids of the objects attached to the gripper in the planning scene, sorted (a query, no Job)."""
        ...

    def clear_octomap(self) -> Job[None]:
        """Empty the occupancy map built from camera clouds."""
        ...

    def update_octomap(self) -> Job[None]:
        """Insert the current camera cloud into the occupancy map (scan_environment)."""
        ...

    def stop(self) -> None:
        """Stop the arm where it is: the safe state after a cancel or a fault."""
        ...


class Gripper(Protocol):
    """FRIDA's gripper driver: open, close, grasp state."""

    def open(self) -> Job[GripperState]:
        """Open fully."""
        ...

    def close(self) -> Job[GripperState]:
        """Close until the fingers stall on an object or shut."""
        ...

    def state(self) -> GripperState:
        """Current opening and contact."""
        ...


# --------------------------------------------------------------------------- hardware seams


class FrameSource(Protocol):
    """A camera: the ZED on the robot, pybullet's camera in sim."""

    def capture(self) -> RGBDFrame:
        """Render or grab one RGB-D frame."""
        ...

    def point_cloud(self, frame: RGBDFrame) -> Any:
        """Return the frame's valid points in link_base as an (N, 3) float64 array, robot removed."""
        ...


class Detector(Protocol):
    """A 2-D detector lifted to 3-D (FRIDA's DetectionHandler)."""

    def detect(self, frame: RGBDFrame, label: str) -> Detection | None:
        """Return the best detection of ``label`` in ``frame``, or None."""
        ...


class ArmDriver(Protocol):
    """The arm's low-level interface: what the xArm driver or the sim gives the motion backend."""

    def joints(self) -> tuple[float, ...]:
        """Measured joint positions, rad."""
        ...

    def efforts(self) -> tuple[float, ...]:
        """Measured joint efforts, N*m."""
        ...

    def execute(self, trajectory: Trajectory) -> Job[None]:
        """Track ``trajectory`` from now on; cancel stops the arm where it is."""
        ...

    def set_joint_velocities(self, qdot: Sequence[float]) -> None:
        """Command joint velocities until the next command (used by guarded descent)."""
        ...

    def stop(self) -> None:
        """Hold the current position."""
        ...


class TaskEvents(Protocol):
    """Told by the task backends what the task is about, as it happens (the sim's oracle follows it).

    A backend that takes one calls it and never depends on what it does; ``None`` is no listener.
    """

    def picking(self, label: str, near: tuple[float, float, float] | None) -> None:
        """Perception is asked for the pick cloud (or a flat grasp) of ``label``, at ``near`` when known."""
        ...

    def attached(self, object_id: str) -> None:
        """The planning scene now carries ``object_id`` with the gripper."""
        ...

    def detached(self, object_id: str) -> None:
        """The planning scene left ``object_id`` where it is."""
        ...


class World(Protocol):
    """The simulated world (sim only): time, ground truth and oracles."""

    control_period: float
    """Seconds of physics advanced per runtime tick."""

    def step(self, dt: float) -> float:
        """Advance physics by about ``dt`` seconds; return the exact time advanced."""
        ...

    def oracle(self, *, status: str | None = None, params: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Ground-truth evaluation of the task so far (lifted, held, placed_upright, ...) of the run's
        objects (``params``), knowing how the run ended (``status``)."""
        ...

    def close(self) -> None:
        """Release the physics client."""
        ...
