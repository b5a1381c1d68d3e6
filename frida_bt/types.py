"""Value types that flow between behaviours and backends.

Frozen dataclasses with SI units: metres, radians, seconds, newtons;
quaternions are xyzw.  Frames are named as in FRIDA's stack: ``link_base``
(arm base; the sim's world frame), ``base_link`` (mobile base), ``link_eef``
(flange), ``gripper_grasp_frame`` (centre between the finger pads: +z is the
approach direction, +y the closing axis), ``camera_optical`` (x right, y down,
z forward).  Arrays are numpy ``float64``; numpy is imported lazily so that
``import frida_bt`` needs only py_trees and PyYAML.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


# --------------------------------------------------------------------------- failures


class FailureKind(enum.Enum):
    """Why a node failed, in the taxonomy of pyrobosim's ExecutionStatus."""

    PRECONDITION = "PRECONDITION"
    PERCEPTION = "PERCEPTION"
    PLANNING = "PLANNING"
    EXECUTION = "EXECUTION"
    POSTCONDITION = "POSTCONDITION"
    TIMEOUT = "TIMEOUT"
    CANCELED = "CANCELED"


class Code:
    """Failure codes recovery nodes may branch on.  Plain strings so plugins can add more."""

    OBJECT_NOT_FOUND = "OBJECT_NOT_FOUND"
    OUT_OF_REACH = "OUT_OF_REACH"
    NO_CLUSTER = "NO_CLUSTER"
    NO_PLANE = "NO_PLANE"
    NO_GRASP = "NO_GRASP"
    NOT_ELONGATED = "NOT_ELONGATED"
    NO_PLACE_POINT = "NO_PLACE_POINT"
    IK_FAILED = "IK_FAILED"
    PLAN_FAILED = "PLAN_FAILED"
    CARTESIAN_INCOMPLETE = "CARTESIAN_INCOMPLETE"
    COLLISION = "COLLISION"
    NO_CONTACT = "NO_CONTACT"
    GRASP_FAILED = "GRASP_FAILED"
    GRASP_SLIPPED = "GRASP_SLIPPED"
    NOT_PLACED = "NOT_PLACED"
    CANDIDATES_EXHAUSTED = "CANDIDATES_EXHAUSTED"
    MISSING_INPUT = "MISSING_INPUT"
    TIMEOUT = "TIMEOUT"
    CANCELED = "CANCELED"
    BACKEND_ERROR = "BACKEND_ERROR"
    BACKEND_UNAVAILABLE = "BACKEND_UNAVAILABLE"
    """A server (ROS 2 service or action) was not found within the discovery deadline; nothing was sent."""
    SERVER_LOST = "SERVER_LOST"
    """The server left the ROS graph while a call to it was open."""
    GOAL_REJECTED = "GOAL_REJECTED"
    """An action server rejected the goal."""
    INJECTED = "INJECTED"
    GUARD_FAILED = "GUARD_FAILED"
    """A guard's condition failed without recording a failure of its own."""
    INTERNAL_ERROR = "INTERNAL_ERROR"
    """A bug in frida_bt's own code (an exception that is not a backend's typed fault): the run ends, unretried."""
    NOT_RETURNED = "NOT_RETURNED"
    """The task's work is done (its result is kept) but the arm did not reach its return pose."""


@dataclass(frozen=True)
class Failure:
    """A structured failure: what kind, which code, a human message, which node."""

    kind: FailureKind
    code: str
    message: str
    node: str = ""

    def at(self, node: str) -> Failure:
        """Return this failure attributed to ``node``."""
        return Failure(self.kind, self.code, self.message, node)

    def as_dict(self) -> dict[str, str]:
        """Return the JSON form used by ``run --json``."""
        return {"kind": self.kind.value, "code": self.code, "message": self.message, "node": self.node}


# --------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class Point:
    """A 3-D point in metres in ``frame``."""

    xyz: Vec3
    frame: str = "link_base"


@dataclass(frozen=True)
class Pose:
    """A pose: position in metres, orientation as an xyzw unit quaternion, in ``frame``."""

    position: Vec3
    orientation: Quat = (0.0, 0.0, 0.0, 1.0)
    frame: str = "link_base"

    def matrix(self) -> np.ndarray:
        """Return the 4x4 homogeneous transform frame <- pose."""
        import numpy as np

        x, y, z, w = self.orientation
        rot = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        out = np.eye(4)
        out[:3, :3] = rot
        out[:3, 3] = self.position
        return out

    @staticmethod
    def from_matrix(m: np.ndarray, frame: str = "link_base") -> Pose:
        """Build a pose from a 4x4 homogeneous transform."""
        import numpy as np

        r = m[:3, :3]
        tr = float(np.trace(r))
        if tr > 0:
            s = 2.0 * np.sqrt(tr + 1.0)
            q = ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s)
        else:
            i = int(np.argmax(np.diag(r)))
            j, k = (i + 1) % 3, (i + 2) % 3
            s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
            v = [0.0, 0.0, 0.0]
            v[i] = 0.25 * s
            v[j] = (r[j, i] + r[i, j]) / s
            v[k] = (r[k, i] + r[i, k]) / s
            q = (v[0], v[1], v[2], (r[k, j] - r[j, k]) / s)
        n = float(np.linalg.norm(q))
        qx, qy, qz, qw = (float(c) / n for c in q)
        x, y, z = (float(c) for c in m[:3, 3])
        return Pose((x, y, z), (qx, qy, qz, qw), frame)


@dataclass(frozen=True)
class CollisionObject:
    """A collision primitive for the planning scene, as FRIDA's CollisionObject msg.

    ``dimensions``: box (x, y, z) full sizes; sphere (radius,); cylinder (radius, height).
    """

    id: str
    shape: str
    pose: Pose
    dimensions: tuple[float, ...]


# --------------------------------------------------------------------------- perception


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels of a ``width`` x ``height`` image."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float


@dataclass(frozen=True, eq=False)
class RGBDFrame:
    """One camera frame: what a ZED (or the sim camera) gives.

    ``depth`` is linear depth in metres along the optical axis, NaN where invalid.
    ``camera_pose`` is link_base <- camera_optical.  ``segmentation`` is sim-only
    ground truth (pybullet body ids, -1 background) and None on a real camera.
    """

    rgb: np.ndarray = field(repr=False)
    depth: np.ndarray = field(repr=False)
    intrinsics: CameraIntrinsics
    camera_pose: Pose
    stamp: float = 0.0
    segmentation: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True)
class Detection:
    """A 2-D detection lifted to 3-D, as FRIDA's ObjectDetection (point in link_base)."""

    label: str
    point: Point
    score: float
    bbox: tuple[int, int, int, int]
    """Pixel box (u_min, v_min, u_max, v_max) in the frame it came from."""


@dataclass(frozen=True, eq=False)
class Cluster:
    """Pick perception's answer: the object's points and its surroundings.

    ``plane`` holds (a, b, c, d) with a*x + b*y + c*z + d = 0 and c > 0.
    ``primitives`` are collision objects for the table, the object and the others.
    """

    label: str
    points: np.ndarray = field(repr=False)
    plane: tuple[float, float, float, float]
    others: np.ndarray = field(repr=False)
    primitives: tuple[CollisionObject, ...] = ()
    scene_points: np.ndarray | None = field(default=None, repr=False)
    """The cropped scene cloud (object, others and table) for grasp collision checks."""

    @property
    def centroid(self) -> Vec3:
        """Mean of the object points, metres."""
        c = self.points.mean(axis=0)
        return (float(c[0]), float(c[1]), float(c[2]))

    @property
    def height(self) -> float:
        """Object height above its lowest point, metres."""
        return float(self.points[:, 2].max() - self.points[:, 2].min())


@dataclass(frozen=True, eq=False)
class PlaneCloud:
    """Place perception's answer: the support surface's points and plane."""

    points: np.ndarray = field(repr=False)
    plane: tuple[float, float, float, float]
    height: float
    obstacles: np.ndarray | None = field(default=None, repr=False)
    """Points standing on the surface (objects), used as occupied cells by the heatmap."""


@dataclass(frozen=True)
class PlaceRequest:
    """FRIDA's PlaceParams, with its JSON special_request parsed into fields."""

    table_height: float = 0.0
    table_height_tolerance: float = 0.0
    is_shelf: bool = False
    prefer_closest: bool = True
    close_to: str = ""
    close_point: Point | None = None
    side: str = ""
    """close_by side: '' | 'close' | 'front' | 'back' | 'left' | 'right' (REP-103: left is +y)."""
    clearance: float = 0.03
    """Extra free radius required around the placed object, metres."""
    object_radius: float = 0.04
    hand: tuple[tuple[float, float, float], ...] = ()
    """Points of the hand that places, relative to the place point on the surface (link_base
    axes), metres: no obstacle may stand where the hand comes down; () = the object's
    footprint alone."""


# --------------------------------------------------------------------------- grasping


@dataclass(frozen=True)
class Grasp:
    """A grasp pose of ``gripper_grasp_frame`` in link_base, ranked by ``score`` (higher is better)."""

    pose: Pose
    width: float
    score: float
    approach: Vec3
    config: str = ""
    """Which approach config produced it: 'top', 'frontal', 'shelf', 'flat', ..."""


@dataclass(frozen=True)
class PickResult:
    """FRIDA's PickResult, passed explicitly from pick to place and pour."""

    object_name: str
    pick_pose: Pose
    grasp_score: float
    object_pick_height: float
    """Height of the grasp frame above the object's lowest point, metres."""
    object_height: float


@dataclass(frozen=True)
class PourPlan:
    """One way to pour: the held container upright with its lip over the bowl, and the tilt about that lip.

    Rotating ``upright`` by a positive angle about ``axis`` through ``lip`` turns the
    container's mouth toward the bowl while the lip stays where it is.
    """

    upright: Pose
    """gripper_grasp_frame pose with the container upright, link_base."""
    lip: Vec3
    """The rim point the container pours over, link_base, metres."""
    axis: Vec3
    """Unit, horizontal tilt axis, link_base."""


# --------------------------------------------------------------------------- motion


@dataclass(frozen=True)
class MotionOptions:
    """FRIDA's MoveToPose / MoveJoints request fields; None (absent) means the backend's default."""

    velocity: float | None = None
    """Velocity scaling 0..1 of the joint limits (FRIDA default 0.15)."""
    acceleration: float | None = None
    planning_time: float | None = None
    """Seconds per planning attempt."""
    planning_attempts: int | None = None
    tolerance_position: float | None = None
    tolerance_orientation: float | None = None
    planner_id: str = ""
    """'' or 'RRTConnect' (OMPL), or 'cartesian' for a straight line."""
    target_link: str = "gripper_grasp_frame"
    allowed_contacts: tuple[str, ...] = ()
    """Scene object ids the arm may touch (the target during approach and grasp)."""
    min_fraction: float = 0.95
    """Cartesian moves: the reached fraction below which the move fails."""
    max_tilt: float | None = None
    """Planned pose moves with an object attached: keep what is up in the hand at the start (the
    held object's up) within this angle (rad) of up along the whole path (None: no limit)."""


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A time-parameterised joint trajectory, densely sampled.

    ``times`` (N,) seconds from start; ``positions`` and ``velocities`` (N, 6) in
    rad and rad/s, for joint1..joint6.
    """

    times: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    velocities: np.ndarray = field(repr=False)

    @property
    def duration(self) -> float:
        """Length of the trajectory in seconds."""
        return float(self.times[-1]) if len(self.times) else 0.0


@dataclass(frozen=True)
class GripperState:
    """What the gripper reports: finger opening and whether the pads touch something."""

    width: float
    """Opening between the pads, metres."""
    contact: bool
    closed: bool
    contact_known: bool = field(default=True, repr=False)  # not in repr: traces print states as they always did
    """False when the gripper cannot sense contact (FRIDA's driver publishes no gripper state):
    ``contact`` is then the command's guess, and a state condition must not trust it."""


@dataclass(frozen=True)
class DescentResult:
    """Result of a force-guarded descent: how far it went and whether it touched."""

    descended: float
    contact: bool
    contact_z: float


JSONValue = Any
