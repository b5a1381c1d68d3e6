"""Perception leaves: detect, cluster, place perception, flat and rim grasp estimates.

FRIDA's DetectionHandler, perception_3d (pick and place perception) and
flat_grasp_estimator, one leaf each.  Every leaf starts one Perception Job
and writes what it returns to its output port; postconditions on the value
(reach, empty clusters) turn a returned value into a Failure with a code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Callable

from frida_bt.backends.base import Job
from frida_bt.behaviours.base import BEHAVIOURS, Action, Port, param
from frida_bt.blackboard import keys
from frida_bt.constants import FLAT_GRASP_SAMPLES, PICK_MAX_DISTANCE
from frida_bt.types import Cluster, Code, Detection, Failure, FailureKind, PlaceRequest, PlaneCloud, Pose

CAMERA = frozenset({"camera"})


@BEHAVIOURS.register("detect")
class Detect(Action):
    """Find ``label`` and lift it to a 3-D point in link_base; reject it beyond reach."""

    @dataclass(frozen=True)
    class Params:
        label: str = param(doc="object label to find, e.g. 'bottle'")
        max_distance: float = param(PICK_MAX_DISTANCE, doc="reject detections farther from link_base, m", min=0.0)

    TARGET = Port("target", keys.TARGET, doc="the detection")
    outputs = (TARGET,)
    resources = CAMERA
    needs = ("perception",)

    def start(self) -> Job[Detection]:
        """Ask perception for the label."""
        return self.backends.perception.detect(self.params.label)

    def finish(self, value: Detection) -> Failure | None:
        """Check the reach (from the arm base, not the camera: FRIDA tested depth) and write the target."""
        distance = math.dist(value.point.xyz, (0.0, 0.0, 0.0))
        if distance > self.params.max_distance:
            return Failure(FailureKind.PERCEPTION, Code.OUT_OF_REACH,
                           f"'{value.label}' is {distance:.2f} m away, beyond {self.params.max_distance:.2f} m")
        self.write(self.TARGET, value)
        return None


@BEHAVIOURS.register("cluster_object")
class ClusterObject(Action):
    """Cluster the detected object from a fresh cloud: points, table plane, primitives."""

    TARGET = Port("target", keys.TARGET, doc="the object to cluster")
    CLUSTER = Port("cluster", keys.CLUSTER, doc="its cluster")
    inputs = (TARGET,)
    outputs = (CLUSTER,)
    resources = CAMERA
    needs = ("perception",)

    def start(self) -> Job[Cluster]:
        """Ask perception for the cluster at the target's point."""
        target = self.read(self.TARGET)
        return self.backends.perception.pick_cloud(target.label, target.point)

    def finish(self, value: Cluster) -> Failure | None:
        """Reject an empty cluster; write it."""
        if len(value.points) == 0:
            return Failure(FailureKind.PERCEPTION, Code.NO_CLUSTER, f"empty cluster for '{value.label}'")
        self.write(self.CLUSTER, value)
        return None


@BEHAVIOURS.register("place_perception")
class PlacePerception(Action):
    """Find the support plane to place on (FRIDA's PlacePerceptionService)."""

    @dataclass(frozen=True)
    class Params:
        table_height: float = param(0.0, doc="expected surface height, m (0 with tolerance 0: any)", min=0.0)
        table_height_tolerance: float = param(0.0, doc="accepted deviation from table_height, m", min=0.0)
        is_shelf: bool = param(False, doc="the surface is a shelf level")

    PLANE = Port("plane", keys.PLANE, doc="the support plane cloud")
    outputs = (PLANE,)
    resources = CAMERA
    needs = ("perception",)

    def start(self) -> Job[PlaneCloud]:
        """Ask perception for the plane."""
        p = self.params
        request = PlaceRequest(table_height=p.table_height, table_height_tolerance=p.table_height_tolerance,
                               is_shelf=p.is_shelf)
        return self.backends.perception.place_cloud(request)

    def finish(self, value: PlaneCloud) -> Failure | None:
        """Reject an empty plane; write it."""
        if len(value.points) == 0:
            return Failure(FailureKind.PERCEPTION, Code.NO_PLANE, "the support plane has no points")
        self.write(self.PLANE, value)
        return None


_POSE = Port("pose", keys.FLAT_POSE, doc="the averaged gripper_grasp_frame pose")


class _EstimatePose(Action):
    """A grasp-pose estimator averaged over several frames (flat or rim)."""

    method = ""
    resources = CAMERA
    needs = ("perception",)

    def start(self) -> Job[Pose]:
        """Start the estimator."""
        estimate: Callable[[str, int], Job[Pose]] = getattr(self.backends.perception, self.method)
        return estimate(self.params.label, self.params.samples)

    def finish(self, value: Pose) -> Failure | None:
        """Write the averaged pose."""
        self.write(_POSE, value)
        return None


@BEHAVIOURS.register("flat_grasp")
class FlatGrasp(_EstimatePose):
    """Estimate a top-down grasp on a flat object's handle, averaged over >= 10 frames (cutlery)."""

    @dataclass(frozen=True)
    class Params:
        label: str = param(doc="the flat object, e.g. 'fork'")
        samples: int = param(FLAT_GRASP_SAMPLES, doc="frames averaged", min=10, max=100)

    method = "flat_grasp"
    outputs = (_POSE,)


@BEHAVIOURS.register("rim_grasp")
class RimGrasp(_EstimatePose):
    """Estimate a grasp on a bowl's or basket's rim, averaged over several frames."""

    @dataclass(frozen=True)
    class Params:
        label: str = param(doc="the rimmed object, e.g. 'bowl'")
        samples: int = param(FLAT_GRASP_SAMPLES, doc="frames averaged", min=1, max=100)

    method = "rim_grasp"
    outputs = (_POSE,)
