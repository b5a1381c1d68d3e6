"""A FrameSource and a Detector over synthetic ray-cast scenes (tests, benches, demos).

``SyntheticCamera`` renders a :class:`~frida_bt.backends.perception.synthetic.Scene`
from a fixed pose; ``LabelDetector`` finds a named object from the frame's
ground-truth labels.  Together they drive :class:`CameraPerception` with no
simulator, on the same frames a real camera would give.
"""

from __future__ import annotations

import numpy as np

from frida_bt.backends.perception import synthetic as syn
from frida_bt.backends.perception.cloud import deproject
from frida_bt.types import CameraIntrinsics, Detection, Point, Pose, RGBDFrame


class SyntheticCamera:
    """A FrameSource over a ray-cast scene; ``segmentation`` holds the scene's labels."""

    def __init__(self, scene: syn.Scene, camera: Pose, intrinsics: CameraIntrinsics,
                 rng: np.random.Generator, noise: float = 0.0) -> None:
        """Render ``scene`` from ``camera`` with depth ``noise`` (std at 1 m) drawn from ``rng``."""
        self.scene, self.camera, self.intrinsics, self.rng, self.noise = scene, camera, intrinsics, rng, noise
        self.captures = 0

    def capture(self) -> RGBDFrame:
        """Render one frame (noise drawn fresh each time)."""
        self.captures += 1
        depth, labels = syn.render(self.scene, self.camera, self.intrinsics, self.rng, noise=self.noise)
        h, w = depth.shape
        return RGBDFrame(np.zeros((h, w, 3), np.uint8), depth, self.intrinsics, self.camera,
                         float(self.captures), labels)

    def point_cloud(self, frame: RGBDFrame) -> np.ndarray:
        """The frame's valid points in link_base, (N, 3) float64, in pixel order."""
        return deproject(frame.depth, frame.intrinsics, frame.camera_pose, max_depth=10.0)

    def labels(self, frame: RGBDFrame) -> np.ndarray:
        """Ground-truth label of each point of :meth:`point_cloud`."""
        assert frame.segmentation is not None
        ok = np.isfinite(frame.depth) & (frame.depth > 0) & (frame.depth < 10.0)
        return frame.segmentation[ok]


class LabelDetector:
    """Detects named objects from the frame's ground-truth labels; misses every ``miss_every``-th call."""

    def __init__(self, names: dict[str, int], miss_every: int = 0) -> None:
        """``names`` maps a label to its scene label id."""
        self.names, self.miss_every, self.calls = names, miss_every, 0

    def detect(self, frame: RGBDFrame, label: str) -> Detection | None:
        """The object's pixel box and its point nearest the median of its points, or None."""
        self.calls += 1
        if label not in self.names or (self.miss_every and self.calls % self.miss_every == 0):
            return None
        assert frame.segmentation is not None
        vv, uu = np.nonzero(frame.segmentation == self.names[label])
        if len(uu) == 0:
            return None
        pts = deproject(frame.depth, frame.intrinsics, frame.camera_pose, max_depth=10.0)
        ok = np.isfinite(frame.depth) & (frame.depth > 0) & (frame.depth < 10.0)
        obj = pts[frame.segmentation[ok] == self.names[label]]
        centre = obj[np.argmin(np.linalg.norm(obj - np.median(obj, axis=0), axis=1))]
        return Detection(label, Point((float(centre[0]), float(centre[1]), float(centre[2]))), 0.9,
                         (int(uu.min()), int(vv.min()), int(uu.max()), int(vv.max())))
