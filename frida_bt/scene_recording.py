"""The scene in a recording: what the backends computed and where the world is, logged from the outside.

A :class:`SceneObserver` sits on the trace's seam (:class:`frida_bt.trace.Trace`
wraps every task backend in a proxy): it is told when a backend Job ends, with
the call's arguments, when a blackboard value is written and when a tick ends.
So it logs the values themselves - the camera frame of each perception call,
the cluster and its collision primitives, every grasp candidate by score and the
one being tried, the place surface, heatmap and points, each move's planned and
executed tool path - and, at every control step, the world's ground truth: the
robot's links, the objects and the pour particles.  Every log call runs on the
tick thread (compute Jobs run in a worker, and rerun's time is per thread).

A backend with no world but an arm it hears (ros2: ``/joint_states``, :class:`HeardArm`)
records the same from what it sees over the wire: the values its calls returned (the
cluster from PickPerceptionService, the candidates from GraspDetection, the place points),
the measured joints at every control step with the links posed from them by the
robot's kinematic model, each move's executed tool path from those joints, and the
tree's status and failure chain.  FRIDA's MoveToPose/MoveJoints results carry no path,
so there is no planned path; the camera frames and the objects' ground truth are the
sim's alone.

Entity paths are in docs/recording.md; :func:`blueprint` lays them out.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from frida_bt.types import Cluster, Detection, Grasp, PlaneCloud, Point, Trajectory

ARROW_LENGTH = 0.08
"""Length of a grasp arrow, metres: it ends at the grasp frame and points along the approach."""
PATH_STRIDE = 5
"""Every PATH_STRIDE-th sample of a trajectory makes its drawn tool path (samples are ~8 ms apart)."""
PERCEPTION_CALLS = ("detect", "pick_cloud", "place_cloud", "flat_grasp", "rim_grasp")
"""Perception methods whose camera frame a recording shows."""
MOVES = ("move_joints", "move_to_pose", "guarded_descent")
"""Motion methods whose tool path a recording draws."""
OUTCOME_COLORS = {"SUCCESS": (40, 200, 60), "FAILURE": (220, 40, 40)}
TRIED_COLOR = (255, 210, 0)
MOVED = 1e-5
"""An object whose position changed less than this (m) since it was last logged is not logged again."""
FLUSH_TICKS = 200
"""The robot's per-tick joints and link poses go to rerun as columns every this many ticks: one call per
link instead of one per link and tick (see docs/recording.md, Cost)."""


def observe_scene(tracer: Any, recorder: Any, kwargs: dict[str, Any]) -> SceneObserver | None:
    """Add a SceneObserver to ``tracer`` when ``recorder`` writes a rerun file; return it."""
    if getattr(recorder, "stream", None) is None:
        return None
    observer = SceneObserver(recorder, kwargs)
    tracer.observers.append(observer)
    return observer


def score_colors(scores: Any) -> np.ndarray:
    """Map scores in [0, 1] to colours from red (0) to green (1), (N, 3) uint8."""
    s = np.clip(np.asarray(scores, dtype=float), 0.0, 1.0)[:, None]
    return (np.array([230, 30, 30]) * (1 - s) + np.array([30, 210, 60]) * s).astype(np.uint8)


class SceneObserver:
    """Log the scene into a rerun RecordingStream from the trace's events (see the module doc)."""

    def __init__(self, recorder: Any, kwargs: dict[str, Any]) -> None:
        import rerun as rr

        self.rr, self.recorder, self.stream = rr, recorder, recorder.stream
        self.world, self.placing = kwargs.get("world"), kwargs.get("placing")
        self._heard = HeardArm.of(kwargs.get("motion")) if self.world is None else None
        self._tool = ToolPath.of(kwargs.get("motion")) or (self._heard.tool if self._heard is not None else None)
        self._try_each: dict[str, str] = {}  # try_each path -> its child's path
        self._written: list[tuple[str, Any]] = []  # blackboard values of the tick being recorded
        self._attempt: dict[str, Any] | None = None  # the grasp being tried
        self._attempts = 0
        self._move: dict[str, Any] | None = None  # the running move's start time and joints so far
        self._object_at: dict[str, tuple[float, ...]] = {}
        self._steps: dict[str, tuple[list[float], list[tuple[float, ...]]]] = {}  # entity -> rows not yet sent
        self._ticks_buffered = 0

    # ------------------------------------------------------------------ trace events

    def begin(self, nodes: list[dict[str, Any]]) -> None:
        """Log what does not move (robot meshes, furniture, object shapes) and the blueprint."""
        paths = [n["path"] for n in nodes]
        for node in nodes:
            if node["type"] == "TryEach":
                self._try_each[node["path"]] = next((p for p in paths if p.rpartition("/")[0] == node["path"]), "")
        self.stream.send_blueprint(blueprint())
        self.recorder.set_time(self.recorder.now)  # the start: before the first tick sets it
        self.stream.log("world", self.rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if self.world is not None:
            log_world_static(self.rr, self.stream, self.world)
            self._log_world()

    def job_started(self, backend: str, method: str, args: tuple[Any, ...]) -> None:
        """Note a move's start (its planned path is drawn from there)."""
        if backend == "motion" and method in MOVES:  # the arm makes one move at a time
            self._move = {"t0": self.recorder.now, "joints": []}

    def job_ended(self, backend: str, method: str, args: tuple[Any, ...], job: Any) -> None:
        """Log a finished Job's value (and, for perception, the camera frame it used)."""
        status = job.poll().value
        value = job.result() if status == "SUCCEEDED" else None
        if backend == "perception" and method in PERCEPTION_CALLS:
            self._log_frame()
        if backend == "motion" and method in MOVES:
            self._end_move(status, value)
            return
        if value is None:
            return
        log = _VALUE_LOGGERS.get(type(value))
        if log is not None:
            log(self, value)
        elif method == "grasps":
            self._log_grasps(value)
        elif method == "place_points":
            self._log_place(args, value)

    def value_written(self, key: str, value: Any) -> None:
        """Keep a blackboard value for this tick's record (a grasp written is the one tried next)."""
        self._written.append((key, value))

    def tick(self, rec: dict[str, Any]) -> None:
        """Close a finished grasp attempt, open the next one, then log the world at this control step."""
        status = rec.get("status", {})
        self._close_attempt(status, by_child=True)
        for _key, value in self._written:
            if isinstance(value, Grasp):
                self._start_attempt(value, status)
                # tried and ended within this tick (fakes): the try_each itself ended with it
                self._close_attempt(status, by_child=False)
        self._written = []
        if self.world is not None:
            self._log_world()
        elif self._heard is not None:
            self._log_heard_arm()

    def end(self, records: list[dict[str, Any]]) -> None:
        """Close an open attempt and log the failure chain of a failed run."""
        from frida_bt.failure_chain import render_failure_chain

        if self._attempt is not None:
            self._end_attempt("STOPPED")
        if self.world is not None or self._heard is not None:
            self._send_steps()
        result = records[-1] if records else {}
        text = render_failure_chain(records) if result.get("status") == "FAILURE" else "the run succeeded"
        self.stream.log("tree/failure_chain", self.rr.TextDocument(text, media_type="text/plain"))

    # ------------------------------------------------------------------ world state

    def _log_world(self) -> None:
        """Buffer this control step's robot links, joints and moved objects; log the particles."""
        world, now = self.world, self.recorder.now
        p, client, robot = world.p, world.client, world.robot
        indices = sorted(robot.link_index.values())
        states = p.getLinkStates(robot.body, indices, computeForwardKinematics=True, physicsClientId=client)
        for index, state in zip(indices, states, strict=True):
            self._buffer(f"world/robot/{world.robot_link_name(index)}", now, (*state[4], *state[5]))
        joints = world.arm.joints()
        self._buffer("world/robot/joints", now, joints)
        if self._move is not None:
            self._move["joints"].append(joints)
        for name, obj in world.objects.items():
            pose = obj.pose()
            key = pose.position + pose.orientation
            if name in self._object_at and max(abs(a - b) for a, b in zip(key, self._object_at[name])) < MOVED:
                continue
            self._object_at[name] = key
            self._buffer(f"world/objects/{name}", now, key)
        if world.particles is not None:
            xyz = [p.getBasePositionAndOrientation(b, physicsClientId=client)[0] for b in world.particles.bodies]
            self.stream.log("world/particles", self.rr.Points3D(xyz, radii=world.particles.spec.radius,
                                                                colors=(240, 140, 25)))
        self._ticks_buffered += 1
        if self._ticks_buffered >= FLUSH_TICKS:
            self._send_steps()

    def _log_heard_arm(self) -> None:
        """Buffer this control step's measured joints and the links posed from them (no world: ros2)."""
        joints = self._heard.joints()
        if joints is None:  # nothing heard yet
            return
        now = self.recorder.now
        self._buffer("world/robot/joints", now, joints)
        for link, row in self._heard.link_rows(joints):
            self._buffer(f"world/robot/{link}", now, row)
        if self._move is not None:
            self._move["joints"].append(joints)
        self._ticks_buffered += 1
        if self._ticks_buffered >= FLUSH_TICKS:
            self._send_steps()

    def _buffer(self, entity: str, t: float, row: tuple[float, ...]) -> None:
        times, rows = self._steps.setdefault(entity, ([], []))
        times.append(t)
        rows.append(row)

    def _send_steps(self) -> None:
        """Send the buffered per-step rows, one column call per entity: Scalars for joints, else poses (xyz, xyzw)."""
        rr = self.rr
        for entity, (times, rows) in self._steps.items():
            values = np.asarray(rows, dtype=float)
            columns = (rr.Scalars.columns(scalars=values) if entity == "world/robot/joints"
                       else rr.Transform3D.columns(translation=values[:, :3], quaternion=values[:, 3:]))
            self.stream.send_columns(entity, indexes=[rr.TimeColumn("sim", duration=times)], columns=columns)
        self._steps, self._ticks_buffered = {}, 0

    # ------------------------------------------------------------------ perception

    def _log_frame(self) -> None:
        frame = getattr(getattr(self.world, "camera", None), "last_frame", None)
        if frame is None:
            return
        rr, stream, k = self.rr, self.stream, frame.intrinsics
        pose = frame.camera_pose
        stream.log("world/camera", rr.Transform3D(translation=pose.position,
                                                  quaternion=rr.Quaternion(xyzw=pose.orientation)))
        stream.log("world/camera/image", rr.Pinhole(focal_length=[k.fx, k.fy], principal_point=[k.cx, k.cy],
                                                    resolution=[k.width, k.height], image_plane_distance=0.15))
        stream.log("world/camera/image/rgb", rr.Image(frame.rgb))
        depth_mm = np.nan_to_num(frame.depth * 1000.0, nan=0.0).clip(0, 65535).astype(np.uint16)
        stream.log("world/camera/image/depth", rr.DepthImage(depth_mm, meter=1000.0))
        # the cloud perception saw: valid depth, the robot's own pixels removed, in the frame's colours
        valid = np.isfinite(frame.depth)
        if frame.segmentation is not None:
            valid &= frame.segmentation != self.world.robot.body
        cloud = self.world.camera.deproject(frame, valid)  # row-major, as frame.rgb[valid]
        _log_points(rr, stream, "world/perception/cloud", cloud, colors=frame.rgb[valid], radius=0.002)

    def _log_detection(self, det: Detection) -> None:
        rr = self.rr
        self.stream.log("world/perception/detection", rr.Points3D([det.point.xyz], radii=0.015, colors=(0, 160, 255),
                                                                   labels=[f"{det.label} {det.score:.2f}"]))
        self.stream.log("world/camera/image/detection", rr.Boxes2D(array=[det.bbox], array_format=rr.Box2DFormat.XYXY,
                                                                     labels=[det.label]))

    def _log_cluster(self, cluster: Cluster) -> None:
        rr, stream = self.rr, self.stream
        if cluster.scene_points is not None:
            _log_points(rr, stream, "world/perception/scene", cluster.scene_points, colors=(150, 150, 150))
        _log_points(rr, stream, "world/perception/cluster", cluster.points, colors=(0, 200, 255), radius=0.004)
        _log_points(rr, stream, "world/perception/others", cluster.others, colors=(255, 120, 0))
        stream.log("world/perception/primitives", rr.Clear(recursive=True))
        for obj in cluster.primitives:
            log_primitive(rr, stream, f"world/perception/primitives/{obj.id}", obj)

    # ------------------------------------------------------------------ grasping

    def _log_grasps(self, grasps: tuple[Grasp, ...]) -> None:
        rr = self.rr
        if not grasps:
            self.stream.log("world/grasping/candidates", rr.Clear(recursive=False))
            return
        scores = np.array([g.score for g in grasps])
        tips, vectors = _arrows(grasps)
        self.stream.log("world/grasping/candidates",
                        rr.Arrows3D(origins=tips - vectors, vectors=vectors, colors=score_colors(scores),
                                    labels=[f"{i + 1}: {g.config} {g.score:.2f}" for i, g in enumerate(grasps)],
                                    show_labels=False),
                        rr.AnyValues(score=scores, width=np.array([g.width for g in grasps])))

    def _close_attempt(self, status: dict[str, str], by_child: bool) -> None:
        """End the open attempt when its try_each's child (or the try_each itself) ended in this tick."""
        if self._attempt is None:
            return
        path = self._attempt["by"]
        child = status.get(self._try_each.get(path, ""))
        ended = child if by_child and child in OUTCOME_COLORS else None
        if ended is None and status.get(path) in ("SUCCESS", "FAILURE", "INVALID"):
            ended = status[path] if status[path] != "INVALID" else "STOPPED"
        if ended is not None:
            self._end_attempt(ended)

    def _start_attempt(self, grasp: Grasp, status: dict[str, str]) -> None:
        # the try_each that offered it is the one whose status, or its child's, changed in this tick
        by = next((p for p in self._try_each if status.get(p) or status.get(self._try_each[p])), "")
        if self._attempt is not None:
            self._end_attempt("STOPPED")
        self._attempts += 1
        self._attempt = {"grasp": grasp, "by": by, "n": self._attempts}
        self._log_attempt(TRIED_COLOR, "trying")

    def _end_attempt(self, outcome: str) -> None:
        self._log_attempt(OUTCOME_COLORS.get(outcome, (128, 128, 128)), outcome)
        self.stream.log("world/grasping/log", self.rr.TextLog(
            f"attempt {self._attempt['n']} ({self._attempt['grasp'].config}, score "
            f"{self._attempt['grasp'].score:.3f}): {outcome}", level="INFO" if outcome == "SUCCESS" else "WARN"))
        self._attempt = None

    def _log_attempt(self, color: tuple[int, int, int], outcome: str) -> None:
        grasp, rr = self._attempt["grasp"], self.rr
        tips, vectors = _arrows((grasp,))
        label = f"attempt {self._attempt['n']}: {grasp.config} {grasp.score:.2f} {outcome}"
        self.stream.log("world/grasping/tried", rr.Arrows3D(origins=tips - vectors, vectors=vectors, colors=[color],
                                                            radii=0.004, labels=[label]),
                        rr.AnyValues(score=[grasp.score], outcome=[outcome], attempt=[self._attempt["n"]]))

    # ------------------------------------------------------------------ placing

    def _log_plane(self, plane: PlaneCloud) -> None:
        _log_points(self.rr, self.stream, "world/placing/surface", plane.points, colors=(120, 120, 200))
        if plane.obstacles is not None:
            _log_points(self.rr, self.stream, "world/placing/obstacles", plane.obstacles, colors=(255, 120, 0))

    def _log_place(self, args: tuple[Any, ...], points: tuple[Point, ...]) -> None:
        rr, stream = self.rr, self.stream
        xyz = np.array([pt.xyz for pt in points])
        stream.log("world/placing/points", rr.Points3D(xyz, radii=[0.012] + [0.007] * (len(xyz) - 1),
                                                       colors=[(255, 0, 200)] * len(xyz),
                                                       labels=[f"{i + 1}" for i in range(len(xyz))]))
        if len(args) >= 2 and isinstance(args[0], PlaneCloud):
            heat = heatmap_points(self.placing, args[0], args[1])
            if heat is not None:
                stream.log("world/placing/heatmap", rr.Points3D(heat[0], colors=score_colors(heat[1]), radii=0.004),
                           rr.AnyValues(score=heat[1]))

    def _log_snapped(self, point: Point) -> None:
        self.stream.log("world/placing/snapped", self.rr.Points3D([point.xyz], radii=0.012, colors=(255, 0, 200)))

    # ------------------------------------------------------------------ motion

    def _end_move(self, status: str, value: Any) -> None:
        move, self._move = self._move, None
        rr, stream = self.rr, self.stream
        if isinstance(value, Trajectory) and len(value.times) > 1:
            if self._tool is not None and move is not None:
                tcp = self._tool(value.positions[::PATH_STRIDE])
                now = self.recorder.now
                self.recorder.set_time(move["t0"])  # drawn from where it was planned
                stream.log("world/motion/planned", rr.LineStrips3D([tcp], colors=(80, 160, 255), radii=0.002))
                self.recorder.set_time(now)
        last = self.world.arm.joints() if self.world is not None else (
            self._heard.joints() if self._heard is not None else None)
        if last is None or move is None or self._tool is None:
            return
        executed = self._tool([*move["joints"], last])
        if len(executed) > 1:
            color = (40, 200, 60) if status == "SUCCEEDED" else (220, 40, 40)
            stream.log("world/motion/executed", rr.LineStrips3D([executed], colors=color, radii=0.003))


_VALUE_LOGGERS = {Detection: SceneObserver._log_detection, Cluster: SceneObserver._log_cluster,
                  PlaneCloud: SceneObserver._log_plane, Point: SceneObserver._log_snapped}
"""Values logged by their type alone, whatever call returned them."""


# --------------------------------------------------------------------------- helpers


def _arrows(grasps: tuple[Grasp, ...]) -> tuple[np.ndarray, np.ndarray]:
    tips = np.array([g.pose.position for g in grasps], dtype=float)
    approach = np.array([g.approach for g in grasps], dtype=float)
    approach /= np.maximum(np.linalg.norm(approach, axis=1, keepdims=True), 1e-9)
    return tips, ARROW_LENGTH * approach


def _log_points(rr: Any, stream: Any, entity: str, points: Any, colors: Any = None, radius: float = 0.003) -> None:
    from frida_bt.recording import MAX_POINTS

    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    stride = max(1, -(-len(pts) // MAX_POINTS))
    cols = colors if colors is None or np.ndim(colors) == 1 else np.asarray(colors)[::stride]
    stream.log(entity, rr.Points3D(pts[::stride], colors=cols, radii=radius))


class ToolPath:
    """gripper_grasp_frame positions along joint paths, from a motion backend's kinematic model.

    Built at the start of a run (nothing plans yet); afterwards only the model's batched numpy FK is used,
    which shares no state with a planner that may be running in a worker.
    """

    def __init__(self, model: Any) -> None:
        q0 = np.zeros((1, 6))
        # the grasp frame in the last joint's frame: fixed, so one FK gives it for every configuration
        self._model = model
        self._offset = np.linalg.inv(model.fk_batch(q0)[0, 5]) @ model.fk(q0[0], "gripper_grasp_frame")[:, 3]

    @staticmethod
    def of(motion: Any) -> ToolPath | None:
        """The tool path of ``motion``'s model, or None when it has no batched FK (fakes)."""
        model = getattr(motion, "model", None)
        return ToolPath(model) if model is not None and hasattr(model, "fk_batch") else None

    def __call__(self, positions: Any) -> np.ndarray:
        """(N, 6) joint positions, rad -> (N, 3) tool positions in link_base, metres."""
        return (self._model.fk_batch(np.asarray(positions, dtype=float))[:, 5] @ self._offset)[:, :3]


class HeardArm:
    """The arm of a backend with no world, as it hears it: the latest ``/joint_states`` (ros2's
    ``motion.joint_states``), and the link frames and tool path of the robot's kinematic model.

    Without the model's library (pinocchio, the ``motion`` extra) only the joints are recorded.
    """

    LINKS = tuple(f"link{i}" for i in range(1, 7))
    """The links posed from the measured joints: joint i's frame is link i's (the xArm6 URDF)."""

    def __init__(self, joint_states: Any, model: Any) -> None:
        self._states, self._model = joint_states, model
        self.tool = ToolPath(model) if model is not None else None

    @staticmethod
    def of(motion: Any) -> HeardArm | None:
        """The heard arm of ``motion`` when it subscribes to joint states, else None (fakes)."""
        states = getattr(motion, "joint_states", None)
        if states is None:
            return None
        try:
            from frida_bt.backends.motion.robot_model import RobotModel
        except ImportError:
            return HeardArm(states, None)
        return HeardArm(states, RobotModel.load())

    def joints(self) -> tuple[float, ...] | None:
        """The latest measured joint1..joint6, rad, or None before the first full message (never waits)."""
        from frida_bt.errors import BackendError

        try:
            return tuple(self._states.arm(0.0))
        except BackendError:
            return None

    def link_rows(self, joints: tuple[float, ...]) -> list[tuple[str, tuple[float, ...]]]:
        """(link, (x, y, z, qx, qy, qz, qw)) in link_base of each of LINKS at ``joints``."""
        if self._model is None:
            return []
        from frida_bt.types import Pose

        frames = self._model.fk_batch(np.asarray([joints], dtype=float))[0]
        rows = []
        for link, m in zip(self.LINKS, frames, strict=True):
            pose = Pose.from_matrix(m)
            rows.append((link, (*pose.position, *pose.orientation)))
        return rows


def heatmap_points(placing: Any, plane: PlaneCloud, request: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """The heatmap's cells with a positive score as (N, 3) points on the plane and scores scaled to [0, 1]."""
    from frida_bt.backends.perception.heatmap import HeatmapPlacing, plane_z, score_map

    if not isinstance(placing, HeatmapPlacing):
        return None

    grid, score = score_map(plane, request, placing.config)
    on = score > 1e-5
    if not on.any():
        return None
    xy = grid.centres[on]
    z = np.array([plane_z(plane.plane, x, y) for x, y in xy])
    s = score[on]
    return np.column_stack([xy, z]), s / s.max()


def log_primitive(rr: Any, stream: Any, entity: str, obj: Any) -> None:
    """Log a CollisionObject (box, cylinder or sphere) at its pose."""
    pose = obj.pose
    stream.log(entity, rr.Transform3D(translation=pose.position, quaternion=rr.Quaternion(xyzw=pose.orientation)))
    _log_shape(rr, stream, f"{entity}/shape", obj.shape, obj.dimensions, (0.0, 0.0, 0.0), 0.0, (255, 200, 0, 90))


def _log_shape(rr: Any, stream: Any, entity: str, shape: str, size: tuple[float, ...], at: tuple[float, ...],
               yaw: float, rgba: tuple[int, ...], static: bool = False) -> None:
    """Log one solid: box (full sizes), cylinder (radius, height) or sphere (radius,), at ``at`` turned by ``yaw``."""
    turn = rr.Quaternion(xyzw=[0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2))])
    if shape == "box":
        arch = rr.Boxes3D(centers=[at], half_sizes=[[s / 2 for s in size]], quaternions=[turn], colors=[rgba],
                          fill_mode="solid")
    elif shape == "cylinder":
        arch = rr.Cylinders3D(centers=[at], radii=[size[0]], lengths=[size[1]], quaternions=[turn], colors=[rgba],
                              fill_mode="solid")
    else:
        arch = rr.Ellipsoids3D(centers=[at], half_sizes=[[size[0]] * 3], colors=[rgba], fill_mode="solid")
    stream.log(entity, arch, static=static)


def log_world_static(rr: Any, stream: Any, world: Any) -> None:
    """Log the robot's link meshes, the furniture's boxes and the objects' shapes, once."""
    p, client, robot = world.p, world.client, world.robot
    for shape in p.getVisualShapeData(robot.body, physicsClientId=client):
        link, mesh, rgba = shape[1], shape[4].decode(), shape[7]
        name = "link_base" if link < 0 else world.robot_link_name(link)
        if Path(mesh).is_file():
            stream.log(f"world/robot/{name}/mesh", rr.Asset3D(path=mesh, albedo_factor=[*rgba[:3], 1.0]), static=True)
    names = {"table": world.table.body_id, "mobile_base": world.mobile_base}
    if world.shelf is not None:
        names["shelf"] = world.shelf.body_id
    for name, body in names.items():
        lo, hi = (np.asarray(c) for c in p.getAABB(body, physicsClientId=client))
        stream.log(f"world/furniture/{name}", rr.Boxes3D(centers=[(lo + hi) / 2], half_sizes=[(hi - lo) / 2],
                                                         colors=[(160, 120, 80, 255)], fill_mode="solid"), static=True)
    for name, obj in world.objects.items():
        rgba = tuple(int(255 * c) for c in obj.spec.rgba)
        for i, part in enumerate(obj.spec.parts):
            _log_shape(rr, stream, f"world/objects/{name}/part{i}", part.shape, part.size, part.position, part.yaw,
                       rgba, static=True)
        stream.log(f"world/objects/{name}", rr.AnyValues(label=[obj.label]), static=True)


def blueprint() -> Any:
    """The layout a recording opens with: the 3D scene, the camera's RGB and depth, the tree's status and log."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="scene", origin="world"),
            rrb.Vertical(
                rrb.Spatial2DView(name="camera rgb", origin="world/camera/image",
                                  contents=["+ $origin/rgb", "+ $origin/detection"]),
                rrb.Spatial2DView(name="camera depth", origin="world/camera/image", contents=["+ $origin/depth"]),
                rrb.TimeSeriesView(name="tree status", origin="tree"),
                rrb.Tabs(rrb.TextLogView(name="tree log", origin="tree/log"),
                         rrb.TextLogView(name="grasps", origin="world/grasping/log"),
                         rrb.TextDocumentView(name="failure chain", origin="tree/failure_chain")),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )
