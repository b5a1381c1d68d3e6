"""Perception, Grasping and Placing over FRIDA's perception services.

=================  ============================================  ==============================
Protocol call      FRIDA endpoint                                type
=================  ============================================  ==============================
detect             /vision/detection_handler                     DetectionHandler
pick_cloud         /manipulation/pick_perception_service, then   PickPerceptionService,
                   /manipulation/place_perception_service, then  PlacePerceptionService,
                   /manipulation/get_collision_objects           GetCollisionObjects
place_cloud        /manipulation/place_perception_service        PlacePerceptionService
flat_grasp         /manipulation/estimate_flat_grasp             EstimateFlatGrasp
rim_grasp          /manipulation/estimate_flat_grasp             EstimateFlatGrasp (FRIDA's
                                                                 estimator classifies by name)
grasps             /manipulation/detect_grasps                   GraspDetection
place_points       /manipulation/heatmap_place_service           HeatmapPlace
snap_to_plane      (computed here: frida_bt's snap on the plane cloud)
=================  ============================================  ==============================

**The cluster.**  FRIDA's pick perception answers with the object's cloud
alone and puts the cluster's collision primitives into the planning scene
itself.  A :class:`~frida_bt.types.Cluster` means more: the table plane,
collision primitives with the ids trees use (``table``, the label,
``other_<i>``) and a scene cloud for grasp checks.  So the client also asks
place perception for the surface the object stands on (its lowest point +-
``TABLE_WINDOW``: the plane), and reads the scene's collision objects back: a
frida_bt server's primitives are used as they are (the sim's meaning exactly);
without them (FRIDA's server sends no sizes) the table box and the object's
primitive are made here with frida_bt's own numpy primitive code, and
neighbours are left to the server's occupancy map, as on FRIDA.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from frida_interfaces.srv import (
    DetectionHandler,
    EstimateFlatGrasp,
    GetCollisionObjects,
    GraspDetection,
    HeatmapPlace,
    PickPerceptionService,
    PlacePerceptionService,
)

from frida_bt.backends.jobs import JobBase, done
from frida_bt.backends.perception.cloud import plane_z
from frida_bt.backends.perception.config import PickConfig
from frida_bt.backends.perception.primitives import object_primitives, table_box
from frida_bt.backends.perception.snap import snap_to_plane
from frida_bt.backends.ros2 import convert
from frida_bt.backends.ros2.calls import Caller
from frida_bt.constants import (
    DETECTION_HANDLER_SERVICE,
    ESTIMATE_FLAT_GRASP_SERVICE,
    GET_COLLISION_OBJECTS_SERVICE,
    GRASP_DETECTION_SERVICE,
    GRIPPER_MAX_OPENING,
    HEATMAP_PLACE_SERVICE,
    PICK_PERCEPTION_SERVICE,
    PLACE_PERCEPTION_SERVICE,
)
from frida_bt.errors import BackendError
from frida_bt.types import Cluster, Code, CollisionObject, FailureKind, Grasp, PlaceRequest, PlaneCloud, Point, Pose

TABLE_WINDOW = 0.05
"""The surface under a cluster is looked for within this of the object's lowest point, metres:
the lowest visible point sits 0-3 cm above the table (the foot is often hidden)."""
PAD_HALF_WIDTH = 0.0125
"""Half the finger pad's width across the closing plane, metres: points within it lie between the pads."""
PAD_HALF_DEPTH = 0.02
"""Half the pad's extent along the approach, metres."""


class RosPerception:
    """Perception over DetectionHandler, pick/place perception and the flat grasp estimator."""

    def __init__(self, caller: Caller, config: PickConfig | None = None) -> None:
        self.caller = caller
        self.config = config if config is not None else PickConfig()

    def detect(self, label: str) -> JobBase[Any]:
        """Ask DetectionHandler for the closest ``label``; OBJECT_NOT_FOUND when it has none."""
        request = DetectionHandler.Request(label=label, labels=[], closest_object=True)

        def answer(response: Any) -> Any:
            found = [d for d in response.detection_array.detections if d.label_text == label]
            if not response.success or not found:
                raise BackendError(FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND, f"'{label}' not seen")
            return convert.detection_from_msg(found[0])

        return self.caller.call(f"detect {label}", DetectionHandler, DETECTION_HANDLER_SERVICE, request, answer,
                                deadline=self.caller.deadlines.quick)

    def pick_cloud(self, label: str, point: Point) -> JobBase[Cluster]:
        """Cluster the object at ``point``, find its table, and read back the server's primitives.

        Three calls: pick perception (``add_collision_objects``: FRIDA's server puts the
        cluster's primitives into the planning scene), place perception around the object's
        foot, and the scene's collision objects; then the Cluster is built in a worker.
        """
        from frida_bt.backends.jobs import ChainJob

        got: dict[str, Any] = {}
        deadline = self.caller.deadlines.perception

        def object_points(response: Any) -> None:
            pts = convert.cloud_from_msg(response.cluster_result)
            if len(pts) == 0:
                raise BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER, f"no cluster of '{label}' at the point")
            got["object"] = pts

        def surface(response: Any) -> None:
            got["surface"] = convert.cloud_from_msg(response.cluster_result)

        def scene(response: Any) -> None:
            got["scene"] = [convert.collision_object_from_msg(m) for m in response.collision_objects
                            if m.type in ("box", "sphere", "cylinder")]

        def pick() -> JobBase[Any]:
            request = PickPerceptionService.Request(point=convert.point_to_msg(point), add_collision_objects=True)
            return self.caller.call(f"pick_cloud {label}", PickPerceptionService, PICK_PERCEPTION_SERVICE, request,
                                    object_points, deadline=deadline)

        def table() -> JobBase[Any]:
            low = float(got["object"][:, 2].min())
            request = PlacePerceptionService.Request(place_params=convert.place_params_to_msg(
                PlaceRequest(table_height=low, table_height_tolerance=TABLE_WINDOW)))
            return self.caller.call(f"pick_cloud {label} table", PlacePerceptionService, PLACE_PERCEPTION_SERVICE,
                                    request, surface, deadline=deadline)

        def primitives() -> JobBase[Any]:
            return self.caller.call(f"pick_cloud {label} scene", GetCollisionObjects, GET_COLLISION_OBJECTS_SERVICE,
                                    GetCollisionObjects.Request(), scene, deadline=self.caller.deadlines.quick)

        def build() -> JobBase[Cluster]:
            return self.caller.compute(f"pick_cloud {label} cluster",
                                       lambda: self._cluster(label, got["object"], point, got["surface"], got["scene"]))

        return ChainJob(f"pick_cloud {label}", [pick, table, primitives, build])

    def _cluster(self, label: str, obj: np.ndarray, point: Point, surface: np.ndarray,
                 scene: list[CollisionObject]) -> Cluster:
        """The Cluster of the object's points on its surface, with the sim's primitive ids.

        The server's own ``table``, ``<label>`` and ``other_<i>`` primitives are used when
        the scene has them (frida_bt's server adds what its perception made); otherwise the
        table box and the object's primitive are made here from the clouds (FRIDA's
        server names its primitives differently and sends no sizes).
        """
        c = self.config
        half = c.crop_xy
        near = (np.abs(surface[:, 0] - point.xyz[0]) <= half) & (np.abs(surface[:, 1] - point.xyz[1]) <= half)
        surface = surface[near]
        if len(surface) >= 3:
            plane = convert.plane_from_points(surface)
        else:  # no table answer: the object stands on a horizontal plane through its lowest point
            plane = (0.0, 0.0, 1.0, -float(obj[:, 2].min()))
        served = {o.id: o for o in scene if o.id in ("table", label) or o.id.startswith("other_")}
        if label in served:
            primitives = [served[k] for k in sorted(served, key=lambda k: (k != "table", k != label, k))]
        else:
            primitives = [table_box(surface, plane, c.table_thickness)] if len(surface) >= 3 else []
            primitives += object_primitives(obj, plane, label, c.primitive, c.primitive_padding, c.sphere_voxel)
            primitives += [o for k, o in sorted(served.items()) if k.startswith("other_")]
        scene_points = np.vstack([_voxels(surface, c.plane_voxel), _voxels(obj, c.voxel)])
        return Cluster(label=label, points=obj, plane=plane, others=np.zeros((0, 3)), primitives=tuple(primitives),
                       scene_points=scene_points)

    def place_cloud(self, request: PlaceRequest) -> JobBase[PlaneCloud]:
        """Ask place perception for the support surface; NO_PLANE when it is empty."""
        msg = PlacePerceptionService.Request(place_params=convert.place_params_to_msg(request))
        return self.caller.call("place_cloud", PlacePerceptionService, PLACE_PERCEPTION_SERVICE, msg, _plane_cloud,
                                deadline=self.caller.deadlines.perception)

    def flat_grasp(self, label: str, samples: int) -> JobBase[Pose]:
        """Ask the flat grasp estimator for ``label``, averaged over ``samples`` frames."""
        return self._estimate(f"flat_grasp {label}", label, samples)

    def rim_grasp(self, label: str, samples: int) -> JobBase[Pose]:
        """Ask the same estimator: FRIDA's flat_grasp_estimator gives rim grasps for rimmed names."""
        return self._estimate(f"rim_grasp {label}", label, samples)

    def _estimate(self, name: str, label: str, samples: int) -> JobBase[Pose]:
        request = EstimateFlatGrasp.Request(object_name=label, num_samples=int(samples))

        def answer(response: Any) -> Pose:
            if not response.success:
                f = convert.failure_from_message(response.message, FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND, name)
                raise BackendError(f.kind, f.code, f.message)
            return convert.pose_from_msg(response.pose)

        return self.caller.call(name, EstimateFlatGrasp, ESTIMATE_FLAT_GRASP_SERVICE, request, answer,
                                deadline=self.caller.deadlines.sampling)


def _voxels(points: np.ndarray, size: float) -> np.ndarray:
    """One point per occupied voxel of ``size`` metres (its centre)."""
    if len(points) == 0:
        return np.zeros((0, 3))
    cells = np.unique(np.floor(points / size).astype(np.int64), axis=0)
    return (cells + 0.5) * size


def _plane_cloud(response: Any) -> PlaneCloud:
    pts = convert.cloud_from_msg(response.cluster_result)
    if len(pts) < 3:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_PLANE, f"place perception found {len(pts)} surface points")
    plane = convert.plane_from_points(pts)
    cx, cy = pts[:, :2].mean(axis=0)
    return PlaneCloud(points=pts, plane=plane, height=float(plane_z(plane, cx, cy)), obstacles=None)


class RosGrasping:
    """Grasping over FRIDA's detect_grasps (GraspDetection; the config name goes in ``cfg_path``)."""

    def __init__(self, caller: Caller) -> None:
        self.caller = caller

    def grasps(self, cluster: Cluster, config: str, max_candidates: int) -> JobBase[tuple[Grasp, ...]]:
        """Ask for grasps of the cluster's cloud; best score first, at most ``max_candidates``.

        The opening of each grasp is the one a frida_bt server sends in ``message``; FRIDA's
        gpd_service sends none, so it is measured on the cluster (:func:`opening`).
        """
        request = GraspDetection.Request(cfg_path=config, pcd_path="", input_cloud=convert.cloud_to_msg(cluster.points))

        def answer(response: Any) -> tuple[Grasp, ...]:
            if not response.success or not response.grasp_poses:
                raise BackendError(FailureKind.PLANNING, Code.NO_GRASP,
                                   f"no '{config}' grasp of '{cluster.label}'" + (f": {response.message}"
                                                                                 if response.message else ""))
            widths = _sent_widths(response.message, len(response.grasp_poses))
            if widths is None:
                widths = [opening(cluster.points, convert.pose_from_msg(p)) for p in response.grasp_poses]
            ranked = convert.grasps_from_msg(response.grasp_poses, response.grasp_scores, config, widths)
            return ranked[:max_candidates]

        return self.caller.call(f"grasps {config}", GraspDetection, GRASP_DETECTION_SERVICE, request, answer,
                                deadline=self.caller.deadlines.perception)


def _sent_widths(message: str, count: int) -> list[float] | None:
    """The openings a frida_bt server sends in ``message`` (JSON ``{"widths": [...]}``), else None."""
    try:
        widths = json.loads(message).get("widths") if message.strip().startswith("{") else None
    except (json.JSONDecodeError, AttributeError):
        return None
    if not isinstance(widths, list) or len(widths) != count:
        return None
    return [float(w) for w in widths]


def opening(points: np.ndarray, pose: Pose) -> float:
    """The object's width between the pads of a grasp at ``pose``, metres (FRIDA sends none).

    The points between the pads (within the pad's width and depth of the closing
    axis, +y of gripper_grasp_frame) span this much along it; clipped to the gripper's
    opening.  0 when no point lies between the pads.
    """
    m = pose.matrix()
    local = (np.asarray(points) - m[:3, 3]) @ m[:3, :3]
    between = (np.abs(local[:, 0]) <= PAD_HALF_WIDTH) & (np.abs(local[:, 2]) <= PAD_HALF_DEPTH)
    if not between.any():
        return 0.0
    return float(min(np.ptp(local[between, 1]), GRIPPER_MAX_OPENING))


class RosPlacing:
    """Placing over FRIDA's heatmap_place_service; snap_to_plane is computed here."""

    def __init__(self, caller: Caller) -> None:
        self.caller = caller

    def place_points(self, plane: PlaneCloud, request: PlaceRequest, max_candidates: int) -> JobBase[tuple[Point, ...]]:
        """Ask the heatmap for a place point on the plane cloud (FRIDA answers with one)."""
        msg = HeatmapPlace.Request(pointcloud=convert.cloud_to_msg(plane.points), **convert.heatmap_request_fields(request))

        def answer(response: Any) -> tuple[Point, ...]:
            # FRIDA's heatmap never sets success: a place point is one that is set.
            if convert.is_unset(response.place_point):
                raise BackendError(FailureKind.PLANNING, Code.NO_PLACE_POINT, "the heatmap found no place point")
            return (convert.point_from_msg(response.place_point),)

        return self.caller.call("place_points", HeatmapPlace, HEATMAP_PLACE_SERVICE, msg, answer,
                                deadline=self.caller.deadlines.perception)

    def snap_to_plane(self, point: Point, plane: PlaneCloud) -> JobBase[Point]:
        """Put ``point`` on the surface under it (frida_bt's fix_position_to_plane, on the plane cloud)."""
        return done("snap_to_plane", snap_to_plane(point, plane))
