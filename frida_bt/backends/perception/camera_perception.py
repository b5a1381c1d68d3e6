"""The ``Perception`` backend over a camera (``FrameSource``) and a 2-D detector.

What FRIDA splits over DetectionHandler, perception_3d and
flat_grasp_estimator: detect a label, cluster the object at a point, find
the place surface, estimate flat and rim grasps.  Everything here works on
link_base clouds and RGB-D frames, so the same class serves the sim camera
and, later, a ZED behind ROS 2.  RANSAC seeds come from the injected
generator: the same generator state gives the same answers.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from frida_bt.backends.base import Detector, FrameSource, JobStatus, TaskEvents
from frida_bt.backends.jobs import ComputeJob, StepJob
from frida_bt.backends.perception import cloud, flat_grasp, pick, place
from frida_bt.backends.perception.config import PerceptionConfig
from frida_bt.errors import BackendError
from frida_bt.types import Cluster, Code, Detection, Failure, FailureKind, PlaceRequest, PlaneCloud, Point, Pose


GIVE_UP_AFTER = 3
"""Frames in a row failing alike, with no success yet, after which a sampling job stops."""


class CameraPerception:
    """Perception from a camera and a detector: pick and place clouds, flat and rim grasps."""

    def __init__(self, source: FrameSource, detector: Detector, config: PerceptionConfig | None = None,
                 rng: np.random.Generator | None = None, events: TaskEvents | None = None) -> None:
        """Keep the camera, detector, settings and random generator; set open3d's thread count.

        Args:
            source: the camera; ``point_cloud`` must give link_base points with the robot removed.
            detector: finds a label in a frame.
            config: perception settings (defaults: FRIDA's numbers, tuned).
            rng: seeds every RANSAC; defaults to ``np.random.default_rng(0)``.
            events: told which object a pick cloud or a flat grasp is asked for (the sim's oracle target).
        """
        self.events = events
        self.source = source
        self.detector = detector
        self.config = config if config is not None else PerceptionConfig()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        cloud.set_threads(self.config.threads)

    def _seed(self) -> int:
        return int(self.rng.integers(0, 2**31 - 1))

    def _detect_now(self, label: str) -> tuple[Any, Detection]:
        frame = self.source.capture()
        found = self.detector.detect(frame, label)
        if found is None:
            raise BackendError(FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND, f"'{label}' not seen")
        return frame, found

    def detect(self, label: str) -> ComputeJob[Detection]:
        """Find ``label``; the point is in link_base.  Fails with OBJECT_NOT_FOUND."""
        return ComputeJob(f"detect {label}", lambda: self._detect_now(label)[1])

    def _pick(self, label: str, point: Point) -> Cluster:
        frame = self.source.capture()
        points = self.source.point_cloud(frame)
        return pick.pick_cluster(points, label, point.xyz, self.config.pick, self._seed())

    def pick_cloud(self, label: str, point: Point) -> ComputeJob[Cluster]:
        """Cluster the object at ``point`` from a fresh cloud.  Fails with NO_CLUSTER or NO_PLANE."""
        if self.events is not None:
            self.events.picking(label, point.xyz)
        return ComputeJob(f"pick_cloud {label}", lambda: self._pick(label, point))

    def _place(self, request: PlaceRequest) -> PlaneCloud:
        points = self.source.point_cloud(self.source.capture())
        return place.plane_cloud(points, request, self.config.place, self._seed(), self.config.heatmap.base_xy)

    def place_cloud(self, request: PlaceRequest) -> ComputeJob[PlaneCloud]:
        """Return the support-plane cloud and its obstacles.  Fails with NO_PLANE."""
        return ComputeJob("place_cloud", lambda: self._place(request))

    def flat_grasp(self, label: str, samples: int) -> StepJob[Pose]:
        """Average ``samples`` (<= 0: FRIDA's 10) flat grasp estimates, one frame per poll.

        Frames where the label is missed or the estimate fails are skipped; after
        ``samples x max_attempts_factor`` frames the job fails with the most frequent code.
        The first ``GIVE_UP_AFTER`` frames failing alike for a reason other than a missed
        detection (a plate is NOT_ELONGATED in every frame) fail the job at once.
        """
        if self.events is not None:
            self.events.picking(label, None)
        return self._sampling_job(f"flat_grasp {label}", label, samples, self._flat_sample, flat_grasp.average_flat)

    def rim_grasp(self, label: str, samples: int) -> StepJob[Pose]:
        """Average ``samples`` rim estimates of a bowl into one rim grasp pose."""
        return self._sampling_job(f"rim_grasp {label}", label, samples, self._rim_sample, _average_rim)

    def _flat_sample(self, label: str) -> flat_grasp.FlatEstimate:
        frame, found = self._detect_now(label)
        return flat_grasp.estimate_flat(frame, found, self.config.flat, self._seed())

    def _rim_sample(self, label: str) -> np.ndarray:
        frame, found = self._detect_now(label)
        return flat_grasp.estimate_rim(frame, found, self.config.flat, self._seed())

    def _sampling_job(self, name: str, label: str, samples: int, sample: Any, fuse: Any) -> StepJob[Pose]:
        """One frame per compute Job, the next started on the poll after the last one's result was taken.

        A frame's render and its estimate run in the compute worker (the sim renders it in the compute
        child, ``backends.child_process``), never in the tick.  Physics stands still while a
        frame's Job is out and steps one control period on the poll that takes its result, so the
        frames see the world as they did when each poll rendered one on the tick thread.
        """
        wanted = samples if samples > 0 else 10
        budget = wanted * self.config.flat.max_attempts_factor
        got: list[Any] = []
        errors: list[Failure] = []
        frame: list[ComputeJob[Any]] = []  # the frame's Job in flight, if any

        def step() -> Any:
            if not frame:
                frame.append(ComputeJob(f"{name} frame {len(got) + len(errors) + 1}", lambda: sample(label)))
            status = frame[0].poll()
            if status is JobStatus.RUNNING:
                return StepJob.PENDING
            job = frame.pop()
            if status is JobStatus.SUCCEEDED:
                got.append(job.result())
            else:
                errors.append(job.failure or Failure(FailureKind.PERCEPTION, Code.BACKEND_ERROR, f"{name} failed"))
            if len(got) >= wanted:
                return fuse(got)
            recent = {f.code for f in errors[-GIVE_UP_AFTER:]}
            shape_fault = not got and len(errors) >= GIVE_UP_AFTER and len(recent) == 1 \
                and Code.OBJECT_NOT_FOUND not in recent
            if shape_fault or len(got) + len(errors) >= budget:
                code = Counter(f.code for f in errors).most_common(1)[0][0]
                last = next(f for f in reversed(errors) if f.code == code)
                raise BackendError(FailureKind.PERCEPTION, code,
                                   f"{len(got)}/{wanted} samples after {budget} frames; {last.message}")
            return StepJob.PENDING

        def cancel() -> None:
            if frame:
                frame[0].cancel()  # releases physics once its function has returned

        return StepJob(name, step, on_cancel=cancel)


def _average_rim(samples: list[np.ndarray]) -> Pose:
    """Median rim point and ring centre over the samples, as a rim grasp pose."""
    stacked = np.array(samples)
    return flat_grasp.rim_pose(np.median(stacked[:, 0], axis=0), np.median(stacked[:, 1], axis=0))
