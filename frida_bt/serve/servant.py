"""What ``serve sim`` does for each request, in frida_bt values (no ROS here).

:class:`SimServant` turns a request (a pose, a label, a cloud) into a Task on
the :class:`~frida_bt.serve.simloop.SimLoop` that owns the sim backends, and
keeps the little state FRIDA's own servers keep between calls:

* **the label of the last detection** -- FRIDA's pick perception gets only a
  point, but the sim's perception files the cluster under a label (its oracle
  judges the object the task clusters), so a point near a recent detection
  takes that detection's label;
* **the last clusters and plane clouds served**, keyed by their float32 bytes
  -- FRIDA's answers carry only the points, while the grasp search and the
  heatmap also use what perception saw around them (the plane, the other
  objects, the obstacles on the surface).  A grasp or heatmap request whose
  cloud is one served here gets that full answer; any other cloud is taken
  alone, its plane fitted to it.

Pick perception also puts the cluster's primitives (table, object, neighbours)
into the planning scene, as FRIDA's perception_3d puts them into MoveIt.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import numpy as np

from frida_bt.backends.jobs import ComputeJob
from frida_bt.constants import RIM_OBJECT_NAMES
from frida_bt.serve.simloop import SimLoop, Task
from frida_bt.types import Cluster, CollisionObject, MotionOptions, PlaceRequest, PlaneCloud, Point, Pose

CACHE_SIZE = 8
"""Clusters (and plane clouds) remembered for the grasp and heatmap requests that follow them."""
LABEL_RADIUS = 0.15
"""A pick point this close to a recent detection, metres, takes its label."""
CONFIG_OF_CFG = {"testing": "frontal", "frontal": "frontal", "shelf": "shelf", "top": "top", "low": "low"}
"""GraspDetection's cfg_path -> the grasp config: FRIDA's cfg file names contain these words."""


def cloud_key(points: np.ndarray) -> str:
    """The identity of a cloud as it crosses the wire (float32 x, y, z)."""
    return hashlib.sha1(np.ascontiguousarray(np.asarray(points).reshape(-1, 3), dtype="<f4").tobytes()).hexdigest()


def grasp_config(cfg_path: str) -> str:
    """Return the grasp config a GraspDetection ``cfg_path`` names ('top' for FRIDA's custom_gripper.cfg)."""
    name = cfg_path.rsplit("/", 1)[-1].lower()
    for word, config in CONFIG_OF_CFG.items():
        if word in name:
            return config
    return "top"


class _Recent(OrderedDict[str, Any]):
    def keep(self, key: str, value: Any) -> None:
        self[key] = value
        self.move_to_end(key)
        while len(self) > CACHE_SIZE:
            self.popitem(last=False)


class SimServant:
    """Requests to the sim backends, as Tasks on the loop that owns them."""

    def __init__(self, loop: SimLoop) -> None:
        self.loop = loop
        self._detections: list[tuple[str, np.ndarray]] = []
        self._clusters = _Recent()
        self._planes = _Recent()

    def _b(self, name: str) -> Any:
        return self.loop.backends[name]

    def forget(self) -> None:
        """Drop what the servant remembers (after a reset)."""
        self._detections.clear()
        self._clusters.clear()
        self._planes.clear()

    # ------------------------------------------------------------------ motion

    def move_to_pose(self, pose: Pose, options: MotionOptions) -> Task:
        """Plan and execute to a pose."""
        return self.loop.submit("move_to_pose", lambda: self._b("motion").move_to_pose(pose, options))

    def move_joints(self, target: Sequence[float], options: MotionOptions) -> Task:
        """Plan and execute to a joint target."""
        return self.loop.submit("move_joints", lambda: self._b("motion").move_joints(tuple(target), options))

    def guarded_descent(self, speed: float, max_distance: float) -> Task:
        """Descend until contact or ``max_distance``."""
        return self.loop.submit("guarded_descent", lambda: self._b("motion").guarded_descent(speed, max_distance))

    def fixed_distance_move(self, distance: float, descend: bool) -> Task:
        """Move the grasp frame straight down (or up) by ``distance`` metres, orientation kept."""
        def start() -> Any:
            tcp = self._b("world").tcp_pose()
            x, y, z = tcp.position
            target = Pose((x, y, z - distance if descend else z + distance), tcp.orientation, tcp.frame)
            return self._b("motion").move_to_pose(target, MotionOptions(planner_id="cartesian"))
        return self.loop.submit("fixed_distance_move", start)

    def stop(self) -> Task:
        """Stop the arm where it is."""
        return self.loop.submit("stop", lambda: self._b("motion").stop())

    def scene(self, name: str, *args: Any) -> Task:
        """A planning-scene call: add_objects, remove_objects, attach, detach, clear_octomap, update_octomap."""
        return self.loop.submit(name, lambda: getattr(self._b("motion"), name)(*args))

    def scene_objects(self) -> Task:
        """The planning scene's objects: (CollisionObject, attached) pairs."""
        def read() -> list[tuple[CollisionObject, bool]]:
            scene = self._b("motion").scene
            return [(obj, oid in scene.attached) for oid, obj in scene.objects.items()]
        return self.loop.submit("get_collision_objects", read)

    def add_objects(self, objects: Sequence[CollisionObject]) -> Task:
        """Add collision objects."""
        return self.scene("add_objects", tuple(objects))

    # ------------------------------------------------------------------ gripper

    def gripper(self, open_: bool) -> Task:
        """Open or close the gripper; the value is the GripperState once the fingers stop."""
        return self.loop.submit("gripper", lambda: self._b("gripper").open() if open_ else self._b("gripper").close())

    def gripper_state(self) -> Task:
        """The gripper's state now."""
        return self.loop.submit("gripper_state", lambda: self._b("gripper").state())

    # ------------------------------------------------------------------ perception

    def detect(self, label: str) -> Task:
        """Detect ``label``; remembered for the pick perception that follows."""
        def start() -> Any:
            job = self._b("perception").detect(label)
            return _Then(job, self._remember_detection)
        return self.loop.submit(f"detect {label}", start)

    def _remember_detection(self, detection: Any) -> Any:
        self._detections = [(detection.label, np.asarray(detection.point.xyz)),
                            *[d for d in self._detections if d[0] != detection.label]][:CACHE_SIZE]
        return detection

    def label_near(self, point: Point) -> str:
        """The label of the recent detection nearest ``point`` (within LABEL_RADIUS), else ''."""
        best, dist = "", LABEL_RADIUS
        for label, xyz in self._detections:
            d = float(np.linalg.norm(xyz - np.asarray(point.xyz)))
            if d <= dist:
                best, dist = label, d
        return best

    def pick_cloud(self, point: Point, label: str = "", add_objects: bool = True) -> Task:
        """Cluster the object at ``point``; the full Cluster is kept for the grasp request, and with
        ``add_objects`` its primitives go into the planning scene."""
        def start() -> Any:
            name = label or self.label_near(point) or "object"
            return _Then(self._b("perception").pick_cloud(name, point),
                         lambda cluster: self._keep_cluster(cluster, add_objects))
        return self.loop.submit("pick_cloud", start)

    def _keep_cluster(self, cluster: Cluster, add_objects: bool) -> Cluster:
        """Keep the cluster for the grasp request; put its primitives into the planning scene.

        FRIDA's perception_3d adds the table box, the object's spheres and the
        neighbours' (``other_*``) to MoveIt itself and answers with the object's cloud
        alone; here the primitives keep the ids the sim's perception gives them
        (``table``, the label, ``other_<i>``), which a client reads back.
        """
        self._clusters.keep(cloud_key(cluster.points), cluster)
        if add_objects and cluster.primitives:
            self._b("motion").add_objects(cluster.primitives)
        return cluster

    def cluster_for(self, points: np.ndarray) -> Cluster:
        """The Cluster served with these points, else one made of the points alone."""
        kept = self._clusters.get(cloud_key(points))
        if kept is not None:
            return kept
        from frida_bt.backends.ros2.convert import plane_from_points

        pts = np.asarray(points, dtype=float)
        low = float(pts[:, 2].min()) if len(pts) else 0.0
        plane = (0.0, 0.0, 1.0, -low)
        try:
            fitted = plane_from_points(pts[pts[:, 2] < low + 0.01]) if len(pts) >= 3 else plane
            plane = fitted if fitted[2] > 0.9 else plane
        except Exception:  # noqa: BLE001 - too few low points: keep the horizontal plane at the bottom
            pass
        return Cluster(self.label_near(Point(tuple(pts.mean(axis=0)))) if len(pts) else "", pts, plane,
                       np.zeros((0, 3)))

    def grasps(self, points: np.ndarray, cfg_path: str, max_candidates: int) -> Task:
        """Ranked grasps of the cluster with these points."""
        def start() -> Any:
            return self._b("grasping").grasps(self.cluster_for(points), grasp_config(cfg_path), max_candidates)
        return self.loop.submit("detect_grasps", start)

    def place_cloud(self, request: PlaceRequest) -> Task:
        """The support-plane cloud; the full PlaneCloud is kept for the heatmap request."""
        def keep(plane: PlaneCloud) -> PlaneCloud:
            self._planes.keep(cloud_key(plane.points), plane)
            return plane
        return self.loop.submit("place_cloud", lambda: _Then(self._b("perception").place_cloud(request), keep))

    def plane_for(self, points: np.ndarray) -> PlaneCloud:
        """The PlaneCloud served with these points, else one made of the points alone."""
        kept = self._planes.get(cloud_key(points))
        if kept is not None:
            return kept
        from frida_bt.backends.ros2.convert import plane_from_points

        plane = plane_from_points(points)
        centre = np.asarray(points).mean(axis=0)
        return PlaneCloud(np.asarray(points, dtype=float), plane, float(centre[2]))

    def place_points(self, points: np.ndarray, request: PlaceRequest, count: int) -> Task:
        """Ranked place points on the plane with these points."""
        return self.loop.submit("heatmap_place",
                                lambda: self._b("placing").place_points(self.plane_for(points), request, count))

    def flat_grasp(self, label: str, samples: int) -> Task:
        """FRIDA's flat_grasp_estimator: a rim grasp for rim objects, a flat grasp otherwise."""
        def start() -> Any:
            perception = self._b("perception")
            return (perception.rim_grasp(label, samples) if label in RIM_OBJECT_NAMES
                    else perception.flat_grasp(label, samples))
        return self.loop.submit(f"flat_grasp {label}", start)

    # ------------------------------------------------------------------ the world (frida_bt extensions)

    def oracle(self) -> Task:
        """The world's ground-truth judgement, as ``world.oracle()`` gives it."""
        return self.loop.submit("oracle", lambda: dict(self._b("world").oracle()))


class _Then(ComputeJob[Any]):
    """A Job that polls ``job`` and, when it succeeded, passes its value through ``then``."""

    def __init__(self, job: Any, then: Any) -> None:
        super().__init__(job.name, lambda: None)
        self._job, self._then = job, then
        self._on_cancel = job.cancel

    def _advance(self) -> None:
        from frida_bt.backends.base import JobStatus

        status = self._job.poll()
        if status is JobStatus.SUCCEEDED:
            self._succeed(self._then(self._job.result()))
        elif status is not JobStatus.RUNNING:
            self._fail(self._job.failure)
