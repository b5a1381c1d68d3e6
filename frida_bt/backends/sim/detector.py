"""The sim's Detector (FRIDA's DetectionHandler): label -> 3-D point, score and pixel box.

It reads the frame's ground-truth segmentation as a perfect 2-D detector
would see it, then lifts the mask to 3-D with the depth: the point is the
median of the object's visible surface points in link_base.  Among several
objects with the label it returns the one nearest the camera, as FRIDA's
``closest_object`` does.  Knobs, all drawn from the injected generator:
``miss_rate`` (return nothing), ``false_positive_rate`` (return another
visible object under the asked label, lower score) and ``point_noise``
(Gaussian metres added to the point).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from frida_bt.types import Detection, Point, RGBDFrame

MIN_PIXELS = 30
"""Fewest visible pixels for a detection: less is an occluded or cut-off object."""


@dataclass(frozen=True)
class DetectorNoise:
    """Seeded corruption of detections."""

    miss_rate: float = 0.0
    false_positive_rate: float = 0.0
    point_noise: float = 0.0


class SimDetector:
    """Detector over sim frames.

    Args:
        camera: the SimCamera (deprojects masks).
        labels: a callable returning {body_id: label} of the detectable objects now.
        noise: misses, false positives and point noise.
        rng: the generator behind the noise.
    """

    def __init__(self, camera: Any, labels: Any, noise: DetectorNoise | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self._camera = camera
        self._labels = labels
        self.noise = noise or DetectorNoise()
        self._rng = rng if rng is not None else np.random.default_rng(0)

    def detect(self, frame: RGBDFrame, label: str) -> Detection | None:
        """Return the nearest visible object labelled ``label`` in ``frame``, or None."""
        if frame.segmentation is None:
            return None
        visible = self._visible(frame)
        wanted = [v for v in visible if v[1] == label]
        score_scale = 1.0
        if self.noise.false_positive_rate > 0 and self._rng.random() < self.noise.false_positive_rate:
            others = [v for v in visible if v[1] != label]
            if others:
                wanted = [others[int(self._rng.integers(len(others)))]]
                score_scale = 0.6
        if not wanted or (self.noise.miss_rate > 0 and self._rng.random() < self.noise.miss_rate):
            return None
        body = min(wanted, key=lambda v: v[2])[0]
        return self._lift(frame, body, label, score_scale)

    def detect_all(self, frame: RGBDFrame) -> list[Detection]:
        """Return one noise-free detection per visible object, nearest first (debugging, snapshots)."""
        out = []
        for body, label, _ in sorted(self._visible(frame), key=lambda v: v[2]):
            det = self._lift(frame, body, label, 1.0)
            if det is not None:
                out.append(det)
        return out

    def _visible(self, frame: RGBDFrame) -> list[tuple[int, str, float]]:
        assert frame.segmentation is not None
        labels = self._labels()
        ids, counts = np.unique(frame.segmentation, return_counts=True)
        out = []
        for body, count in zip(ids.tolist(), counts.tolist()):
            if body in labels and count >= MIN_PIXELS:
                depths = frame.depth[frame.segmentation == body]
                depths = depths[np.isfinite(depths)]
                if len(depths):
                    out.append((body, labels[body], float(np.median(depths))))
        return out

    def _lift(self, frame: RGBDFrame, body: int, label: str, score_scale: float) -> Detection | None:
        assert frame.segmentation is not None
        mask = frame.segmentation == body
        points = self._camera.deproject(frame, mask)
        if len(points) < MIN_PIXELS:
            return None
        point = np.median(points, axis=0)
        if self.noise.point_noise > 0:
            point = point + self._rng.normal(0.0, self.noise.point_noise, 3)
        rows, cols = np.nonzero(mask)
        bbox = (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max()))
        # Score: confident when much of the object shows; a partial view scores lower.
        score = score_scale * float(min(1.0, 0.5 + len(points) / 4000.0))
        return Detection(label, Point((float(point[0]), float(point[1]), float(point[2]))), round(score, 4), bbox)
