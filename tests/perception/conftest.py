"""Synthetic cameras and a ground-truth detector for perception tests (no simulator needed)."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.perception import synthetic as syn
from frida_bt.backends.perception.cloud import deproject
from frida_bt.types import CameraIntrinsics, Detection, Point, Pose, RGBDFrame


class SyntheticCamera:
    """A FrameSource over a ray-cast scene; segmentation holds the synthetic labels."""

    def __init__(self, scene: syn.Scene, camera: Pose, intrinsics: CameraIntrinsics,
                 rng: np.random.Generator, noise: float = 0.0) -> None:
        self.scene, self.camera, self.intrinsics, self.rng, self.noise = scene, camera, intrinsics, rng, noise
        self.captures = 0

    def capture(self) -> RGBDFrame:
        self.captures += 1
        depth, labels = syn.render(self.scene, self.camera, self.intrinsics, self.rng, noise=self.noise)
        h, w = depth.shape
        return RGBDFrame(np.zeros((h, w, 3), np.uint8), depth, self.intrinsics, self.camera,
                         float(self.captures), labels)

    def point_cloud(self, frame: RGBDFrame) -> np.ndarray:
        return deproject(frame.depth, frame.intrinsics, frame.camera_pose, max_depth=10.0)


class LabelDetector:
    """Detects a named object from the frame's segmentation (ground truth)."""

    def __init__(self, names: dict[str, int], miss_every: int = 0) -> None:
        self.names, self.miss_every, self.calls = names, miss_every, 0

    def detect(self, frame: RGBDFrame, label: str) -> Detection | None:
        self.calls += 1
        if label not in self.names or (self.miss_every and self.calls % self.miss_every == 0):
            return None
        vv, uu = np.nonzero(frame.segmentation == self.names[label])
        if len(uu) == 0:
            return None
        pts = deproject(frame.depth, frame.intrinsics, frame.camera_pose, max_depth=10.0)
        mask = frame.segmentation[np.isfinite(frame.depth)] == self.names[label]
        obj = pts[mask]
        centre = obj[np.argmin(np.linalg.norm(obj - np.median(obj, axis=0), axis=1))]
        return Detection(label, Point(tuple(float(c) for c in centre)), 0.9,
                         (int(uu.min()), int(vv.min()), int(uu.max()), int(vv.max())))


def scene_cloud(scene: syn.Scene, camera: Pose, intrinsics: CameraIntrinsics, rng: np.random.Generator,
                noise: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) and their labels (N,) of one render."""
    depth, labels = syn.render(scene, camera, intrinsics, rng, noise=noise)
    ok = np.isfinite(depth)
    return deproject(depth, intrinsics, camera, max_depth=10.0), labels[ok]


@pytest.fixture
def vga() -> CameraIntrinsics:
    """640x480 ZED-like intrinsics: fast enough for many scenes per test."""
    return syn.zed_intrinsics(640, 360)
