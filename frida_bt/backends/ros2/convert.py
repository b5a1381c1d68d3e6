"""ROS 2 messages <-> frida_bt value types, for the ros2 client and the servers alike.

FRIDA's wire contract is frida_interfaces at home2 17dff8b6 plus geometry_msgs
and sensor_msgs.  Frames: frida_bt works in ``link_base`` (the arm base); FRIDA's
perception answers in ``base_link`` (the mobile base).  A message in
``base_link`` is turned into ``link_base`` with FRIDA's fixed arm mount
(:data:`LINK_BASE_IN_BASE_LINK`); any other frame needs TF, which this module does
not do, so it is refused with a located error instead of being used as if it
were link_base.

Clouds are (N, 3) float64 arrays on our side and ``sensor_msgs/PointCloud2``
with float32 ``x, y, z`` fields on the wire, converted with numpy views (no
per-point Python loop).

Outcome codes: FRIDA's results carry only ``int32 success``.  A motion result
with ``success <= 0`` names its failure by the MoveIt error code the failure is
(:data:`MOTION_CODES`), so the client can give the tree the same code the sim
gives (IK_FAILED, COLLISION, ...).  A perception or grasp answer that fails
carries ``"CODE: text"`` in its ``message`` string (:func:`failure_message`).
"""

from __future__ import annotations

import array
import json
import math
import re
from collections.abc import Sequence
from typing import Any

import numpy as np
from frida_interfaces.msg import CollisionObject as CollisionObjectMsg
from frida_interfaces.msg import ObjectDetection
from frida_interfaces.msg import PickResult as PickResultMsg
from frida_interfaces.msg import PlaceParams
from geometry_msgs.msg import Point as PointMsg
from geometry_msgs.msg import PointStamped, PoseStamped
from sensor_msgs.msg import PointCloud2, PointField

from frida_bt.errors import BackendError
from frida_bt.types import (
    Code,
    CollisionObject,
    DescentResult,
    Detection,
    Failure,
    FailureKind,
    Grasp,
    PickResult,
    PlaceRequest,
    Point,
    Pose,
)

LINK_BASE = "link_base"
BASE_LINK = "base_link"

LINK_BASE_IN_BASE_LINK = Pose((0.041, -0.004, 0.521), (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)),
                              BASE_LINK)
"""FRIDA's arm mount: link_base in base_link (xyz (0.041, -0.004, 0.521) m, yaw +90 deg)."""

_BASE_LINK_TO_LINK_BASE = np.linalg.inv(LINK_BASE_IN_BASE_LINK.matrix())


class FrameError(BackendError):
    """A message in a frame that needs TF to reach link_base."""

    def __init__(self, frame: str, what: str) -> None:
        super().__init__(FailureKind.PERCEPTION, Code.BACKEND_ERROR,
                         f"{what} is in frame '{frame}': only '{LINK_BASE}' and '{BASE_LINK}' are understood "
                         "without TF; ask the server for link_base")


def _to_link_base(m: np.ndarray, frame: str, what: str) -> np.ndarray:
    """Return the 4x4 transform ``m`` (given in ``frame``) in link_base."""
    if frame in (LINK_BASE, ""):
        return m
    if frame == BASE_LINK:
        return _BASE_LINK_TO_LINK_BASE @ m
    raise FrameError(frame, what)


# --------------------------------------------------------------------------- poses and points


def to_wire(value: float | None) -> float:
    """A MotionOptions field for a FRIDA goal: absent (None) goes out as 0, which FRIDA's
    motion_planning_server reads as "use my default" (and max_tilt 0 as "no limit")."""
    return 0.0 if value is None else float(value)


def from_wire(value: float) -> float | None:
    """A FRIDA goal's field as a MotionOptions field: 0 ("the server's default") is None."""
    return None if value == 0 else float(value)


def pose_to_msg(pose: Pose) -> PoseStamped:
    """Return ``pose`` as a PoseStamped in its own frame (stamp 0: TF's 'latest')."""
    msg = PoseStamped()
    msg.header.frame_id = pose.frame
    p, q = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = (float(v) for v in pose.position)
    q.x, q.y, q.z, q.w = (float(v) for v in pose.orientation)
    return msg


def pose_from_msg(msg: PoseStamped) -> Pose:
    """Return a PoseStamped as a link_base Pose (from base_link by FRIDA's mount).

    Raises:
        FrameError: the pose is in a frame that needs TF.
    """
    p, q = msg.pose.position, msg.pose.orientation
    pose = Pose((p.x, p.y, p.z), _unit((q.x, q.y, q.z, q.w)), LINK_BASE)
    frame = msg.header.frame_id
    if frame in (LINK_BASE, ""):
        return pose
    return Pose.from_matrix(_to_link_base(pose.matrix(), frame, "a pose"), LINK_BASE)


def _unit(q: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    n = math.sqrt(sum(c * c for c in q))
    if n < 1e-12:
        return (0.0, 0.0, 0.0, 1.0)  # an all-zero quaternion (an unset field) means no rotation
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def point_to_msg(point: Point | None) -> PointStamped:
    """Return ``point`` as a PointStamped; None gives the all-zero point FRIDA reads as 'unset'."""
    msg = PointStamped()
    if point is None:
        return msg
    msg.header.frame_id = point.frame
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in point.xyz)
    return msg


def point_from_msg(msg: PointStamped) -> Point:
    """Return a PointStamped as a link_base Point.

    Raises:
        FrameError: the point is in a frame that needs TF (e.g. the camera's).
    """
    xyz = (float(msg.point.x), float(msg.point.y), float(msg.point.z))
    m = np.eye(4)
    m[:3, 3] = xyz
    out = _to_link_base(m, msg.header.frame_id, "a point")[:3, 3]
    return Point((float(out[0]), float(out[1]), float(out[2])), LINK_BASE)


def is_unset(msg: PointStamped) -> bool:
    """Whether a PointStamped is FRIDA's 'no point' (every coordinate 0)."""
    return msg.point.x == 0.0 and msg.point.y == 0.0 and msg.point.z == 0.0


# --------------------------------------------------------------------------- clouds

_XYZ_FIELDS = ("x", "y", "z")
_NUMPY_OF_FIELD = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}


def cloud_to_msg(points: np.ndarray, frame: str = LINK_BASE) -> PointCloud2:
    """Return an (N, 3) array as an unorganised PointCloud2 with float32 x, y, z (12-byte points)."""
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3), dtype="<f4")
    msg = PointCloud2()
    msg.header.frame_id = frame
    msg.height, msg.width = 1, len(pts)
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate(_XYZ_FIELDS)]
    msg.is_bigendian = False
    msg.point_step, msg.row_step = 12, 12 * len(pts)
    msg.is_dense = bool(np.isfinite(pts).all())
    data = array.array("B")
    data.frombytes(pts.tobytes())  # an array('B') is taken as is; bytes would be checked element by element
    msg.data = data
    return msg


def cloud_from_msg(msg: PointCloud2) -> np.ndarray:
    """Return a PointCloud2's finite points as an (N, 3) float64 array in link_base.

    Any point layout is read (extra fields such as rgb, padding, float64 fields,
    organised clouds); points with a NaN or inf coordinate are dropped.

    Raises:
        BackendError: the cloud has no x, y or z field, or a type other than float32/float64.
        FrameError: the cloud is in a frame that needs TF.
    """
    if msg.width * msg.height == 0:
        return np.zeros((0, 3))
    fields = {f.name: f for f in msg.fields}
    missing = [n for n in _XYZ_FIELDS if n not in fields]
    bad = [n for n in _XYZ_FIELDS if n in fields and fields[n].datatype not in _NUMPY_OF_FIELD]
    if missing or bad:
        raise BackendError(FailureKind.PERCEPTION, Code.BACKEND_ERROR,
                           f"PointCloud2 needs float x, y, z fields (missing {missing}, unsupported type {bad})")
    order = ">" if msg.is_bigendian else "<"
    dtype = np.dtype({"names": list(_XYZ_FIELDS),
                      "formats": [order + _NUMPY_OF_FIELD[fields[n].datatype] for n in _XYZ_FIELDS],
                      "offsets": [fields[n].offset for n in _XYZ_FIELDS], "itemsize": msg.point_step})
    raw = np.frombuffer(memoryview(msg.data), dtype=np.uint8)
    rows = raw.reshape(msg.height, msg.row_step)[:, : msg.width * msg.point_step]
    records = np.ascontiguousarray(rows).view(dtype).reshape(-1)
    pts = np.column_stack([records[n].astype(np.float64) for n in _XYZ_FIELDS])
    pts = pts[np.isfinite(pts).all(axis=1)]
    frame = msg.header.frame_id
    if frame in (LINK_BASE, ""):
        return np.ascontiguousarray(pts)
    m = _to_link_base(np.eye(4), frame, "a cloud")
    return np.ascontiguousarray(pts @ m[:3, :3].T + m[:3, 3])


# --------------------------------------------------------------------------- scene objects

_SHAPES = ("box", "sphere", "cylinder")


def collision_object_to_msg(obj: CollisionObject) -> CollisionObjectMsg:
    """Return a collision object as FRIDA's msg: box (x, y, z) sizes, sphere x = radius,
    cylinder x = radius and z = height (motion_planning_server reads them so)."""
    msg = CollisionObjectMsg()
    msg.id, msg.type, msg.pose = obj.id, obj.shape, pose_to_msg(obj.pose)
    d = tuple(float(v) for v in obj.dimensions)
    if obj.shape == "box":
        msg.dimensions = PointMsg(x=d[0], y=d[1], z=d[2])
    elif obj.shape == "sphere":
        msg.dimensions = PointMsg(x=d[0])
    elif obj.shape == "cylinder":
        msg.dimensions = PointMsg(x=d[0], z=d[1])
    else:
        raise ValueError(f"collision object '{obj.id}': shape '{obj.shape}' is not one of {_SHAPES}")
    return msg


def collision_object_from_msg(msg: CollisionObjectMsg) -> CollisionObject:
    """Return FRIDA's CollisionObject msg as a CollisionObject (meshes are not supported).

    Raises:
        BackendError: the type is a mesh or unknown.
    """
    d = msg.dimensions
    dims = {"box": (d.x, d.y, d.z), "sphere": (d.x,), "cylinder": (d.x, d.z)}.get(msg.type)
    if dims is None:
        raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR,
                           f"collision object '{msg.id}': type '{msg.type}' is not one of {_SHAPES}")
    return CollisionObject(msg.id, msg.type, pose_from_msg(msg.pose), tuple(float(v) for v in dims))


# --------------------------------------------------------------------------- perception


def detection_to_msg(detection: Detection, label_id: int = 0) -> ObjectDetection:
    """Return a detection as FRIDA's ObjectDetection (bbox in pixels, point3d in its frame)."""
    msg = ObjectDetection()
    msg.label, msg.label_text, msg.score = int(label_id), detection.label, float(detection.score)
    msg.xmin, msg.ymin, msg.xmax, msg.ymax = (float(v) for v in detection.bbox)
    msg.point3d = point_to_msg(detection.point)
    return msg


def detection_from_msg(msg: ObjectDetection) -> Detection:
    """Return FRIDA's ObjectDetection as a Detection with its point in link_base.

    Raises:
        FrameError: point3d is in a camera frame (FRIDA's DetectionHandler answers in the
            camera frame with z = depth; the link_base point needs TF).
    """
    bbox = (int(round(msg.xmin)), int(round(msg.ymin)), int(round(msg.xmax)), int(round(msg.ymax)))
    return Detection(msg.label_text, point_from_msg(msg.point3d), float(msg.score), bbox)


def plane_from_points(points: np.ndarray) -> tuple[float, float, float, float]:
    """Least-squares plane (a, b, c, d), unit normal with c > 0, through a surface cloud.

    FRIDA's place perception answers with the plane's inlier cloud only; the plane is
    its best fit (the smallest principal axis is the normal).
    """
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 3:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_PLANE, f"{len(pts)} surface points: no plane")
    centre = pts.mean(axis=0)
    normal = np.linalg.svd(pts - centre, full_matrices=False)[2][2]
    if normal[2] < 0:
        normal = -normal
    return (float(normal[0]), float(normal[1]), float(normal[2]), float(-normal @ centre))


def place_params_to_msg(request: PlaceRequest) -> PlaceParams:
    """Return the PlaceParams of a place request (the fields FRIDA's place perception reads)."""
    msg = PlaceParams()
    msg.table_height = float(request.table_height)
    msg.table_height_tolerance = float(request.table_height_tolerance)
    msg.is_shelf = bool(request.is_shelf)
    msg.close_to = request.close_to
    msg.special_request = special_request(request)
    return msg


def place_request_from_msg(msg: PlaceParams) -> PlaceRequest:
    """Return the PlaceRequest that PlaceParams describe (special_request parsed)."""
    return _with_special(PlaceRequest(table_height=float(msg.table_height),
                                      table_height_tolerance=float(msg.table_height_tolerance),
                                      is_shelf=bool(msg.is_shelf), close_to=msg.close_to), msg.special_request)


FRIDA_BT_KEY = "frida_bt"
"""special_request key of the frida_bt placing fields FRIDA has no field for (FRIDA's heatmap ignores it)."""


def special_request(request: PlaceRequest) -> str:
    """Return the JSON special_request of a place request.

    FRIDA's documented form is ``{"request": "close_by", "object": ..., "position": ...}``;
    frida_bt's clearance, object radius and hand points ride under ``"frida_bt"``.
    """
    out: dict[str, Any] = {}
    if request.side or request.close_to:
        out.update(request="close_by", object=request.close_to, position=request.side)
    out[FRIDA_BT_KEY] = {"clearance": request.clearance, "object_radius": request.object_radius,
                         "hand": [list(p) for p in request.hand], "prefer_closest": request.prefer_closest}
    return json.dumps(out, separators=(",", ":"))


def _with_special(request: PlaceRequest, text: str) -> PlaceRequest:
    from dataclasses import replace

    if not text.strip():
        return request
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR, f"special_request is not JSON: {e}") from e
    extra = data.get(FRIDA_BT_KEY, {})
    fields: dict[str, Any] = {}
    if data.get("request") == "close_by":
        fields.update(close_to=str(data.get("object", request.close_to)), side=str(data.get("position", "")))
    for key in ("clearance", "object_radius"):
        if key in extra:
            fields[key] = float(extra[key])
    if "hand" in extra:
        fields["hand"] = tuple(tuple(float(v) for v in p) for p in extra["hand"])
    if "prefer_closest" in extra:
        fields["prefer_closest"] = bool(extra["prefer_closest"])
    return replace(request, **fields)


def heatmap_request_fields(request: PlaceRequest) -> dict[str, Any]:
    """Return HeatmapPlace's request fields (but the cloud) for a place request."""
    return {"prefer_closest": bool(request.prefer_closest), "close_point": point_to_msg(request.close_point),
            "special_request": special_request(request)}


def place_request_from_heatmap(req: Any) -> PlaceRequest:
    """Return the PlaceRequest a HeatmapPlace request describes (the server side of the above)."""
    close = None if is_unset(req.close_point) else point_from_msg(req.close_point)
    base = PlaceRequest(prefer_closest=bool(req.prefer_closest), close_point=close)
    return _with_special(base, req.special_request)


# --------------------------------------------------------------------------- grasps and picks


def grasps_to_msg(grasps: Sequence[Grasp]) -> tuple[list[PoseStamped], list[float]]:
    """Return GraspDetection's ``grasp_poses`` and ``grasp_scores`` for ranked grasps."""
    return [pose_to_msg(g.pose) for g in grasps], [float(g.score) for g in grasps]


def grasps_from_msg(poses: Sequence[PoseStamped], scores: Sequence[float], config: str,
                    widths: Sequence[float] | None = None) -> tuple[Grasp, ...]:
    """Return GraspDetection's poses and scores as Grasps, best score first.

    The approach is the pose's +z (gripper_grasp_frame).  FRIDA sends no opening, so
    ``widths`` (one per pose, metres) comes from the caller; 0 without it.
    """
    if len(scores) not in (0, len(poses)):
        raise BackendError(FailureKind.PLANNING, Code.BACKEND_ERROR,
                           f"{len(poses)} grasp poses but {len(scores)} scores")
    out = []
    for i, msg in enumerate(poses):
        pose = pose_from_msg(msg)
        approach = pose.matrix()[:3, 2]
        score = float(scores[i]) if len(scores) else 1.0 - i / max(len(poses), 1)
        width = float(widths[i]) if widths is not None else 0.0
        out.append(Grasp(pose, width, score, (float(approach[0]), float(approach[1]), float(approach[2])), config))
    return tuple(sorted(out, key=lambda g: -g.score))


def pick_result_to_msg(result: PickResult) -> PickResultMsg:
    """Return a PickResult as FRIDA's msg."""
    msg = PickResultMsg()
    msg.pick_pose, msg.grasp_score, msg.object_name = pose_to_msg(result.pick_pose), float(result.grasp_score), \
        result.object_name
    msg.object_pick_height, msg.object_height = float(result.object_pick_height), float(result.object_height)
    return msg


def pick_result_from_msg(msg: PickResultMsg) -> PickResult:
    """Return FRIDA's PickResult msg as a PickResult in link_base."""
    return PickResult(msg.object_name, pose_from_msg(msg.pick_pose), float(msg.grasp_score),
                      float(msg.object_pick_height), float(msg.object_height))


def descent_to_json(result: DescentResult) -> str:
    """Return a guarded descent's result as the JSON the frida_bt descent service answers with."""
    return json.dumps({"descended": result.descended, "contact": result.contact, "contact_z": result.contact_z})


def descent_from_json(text: str) -> DescentResult:
    """Return the DescentResult of the descent service's JSON message.

    Raises:
        BackendError: the message is not the JSON :func:`descent_to_json` writes.
    """
    try:
        data = json.loads(text)
        return DescentResult(float(data["descended"]), bool(data["contact"]), float(data["contact_z"]))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
        raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"bad guarded descent answer {text!r}") from e


# --------------------------------------------------------------------------- outcome codes

SUCCESS = 1
"""``success`` of a result that succeeded (FRIDA: any nonzero)."""

MOTION_CODES: dict[int, tuple[FailureKind, str]] = {
    -1: (FailureKind.PLANNING, Code.PLAN_FAILED),            # PLANNING_FAILED
    -2: (FailureKind.PLANNING, Code.CARTESIAN_INCOMPLETE),   # INVALID_MOTION_PLAN
    -3: (FailureKind.EXECUTION, Code.COLLISION),             # MOTION_PLAN_INVALIDATED_BY_ENVIRONMENT_CHANGE
    -4: (FailureKind.EXECUTION, Code.BACKEND_ERROR),         # CONTROL_FAILED
    -6: (FailureKind.TIMEOUT, Code.TIMEOUT),                 # TIMED_OUT
    -7: (FailureKind.CANCELED, Code.CANCELED),               # PREEMPTED
    -12: (FailureKind.PLANNING, Code.COLLISION),             # GOAL_IN_COLLISION (or the start)
    -31: (FailureKind.PLANNING, Code.IK_FAILED),             # NO_IK_SOLUTION
}
"""A failed motion result's ``success``: the MoveIt error code of its failure (moveit_msgs/MoveItErrorCodes)."""

_CODE_OF_FAILURE = {v: k for k, v in MOTION_CODES.items()}
_CODE_OF_CODE = {code: k for k, (_, code) in sorted(MOTION_CODES.items(), reverse=True)}


def motion_success(failure: Failure | None) -> int:
    """Return the ``success`` a motion result carries for ``failure`` (None: succeeded)."""
    if failure is None:
        return SUCCESS
    return _CODE_OF_FAILURE.get((failure.kind, failure.code), _CODE_OF_CODE.get(failure.code, -1))


def motion_failure(success: int, what: str, detail: str = "") -> Failure | None:
    """Return the Failure a motion result's ``success`` means, None when it succeeded.

    FRIDA's own servers answer 0 for any failure: that reads as PLAN_FAILED.
    """
    if success > 0:
        return None
    kind, code = MOTION_CODES.get(success, (FailureKind.PLANNING, Code.PLAN_FAILED) if success == 0
                                  else (FailureKind.EXECUTION, Code.BACKEND_ERROR))
    return Failure(kind, code, f"{what} failed (success {success})" + (f": {detail}" if detail else ""))


_CODED = re.compile(r"^([A-Z][A-Z0-9_]+):\s*(.*)$", re.S)


def failure_message(failure: Failure) -> str:
    """Return the ``message`` string a failed service answer carries: ``CODE: text``."""
    return f"{failure.code}: {failure.message}"


def failure_from_message(message: str, kind: FailureKind, default_code: str, what: str) -> Failure:
    """Return the Failure of a failed answer's ``message``: its leading ``CODE:`` or ``default_code``."""
    m = _CODED.match(message.strip())
    if m:
        return Failure(kind, m.group(1), m.group(2) or what)
    return Failure(kind, default_code, f"{what}: {message}" if message else what)
