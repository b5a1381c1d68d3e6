"""A still of a recording: the camera's frame at the grasp search, with what the run computed drawn over it.

Everything comes from the ``.rrd`` itself (read with rerun's reader): the RGB
frame in effect at that time, the camera's pose and intrinsics, the chosen
cluster's points (cyan), every grasp candidate as its approach arrow coloured
by score (red 0 .. green 1), the candidate that was tried in its outcome's
colour, and the tool's planned paths after that time (blue).

    frida-bt frame pick.rrd frame.png [--at SECONDS]
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from frida_bt.recording import read_recording, value_at

Rows = list[tuple[float | None, dict[str, Any]]]
NEAR = 0.3
"""Nothing closer to the camera than this (m) is drawn: the tool's path starts beside the lens."""


def _image(rows: Rows, t: float) -> np.ndarray:
    fmt = value_at(rows, t, "Image:format")[0]
    buffer = np.asarray(value_at(rows, t, "Image:buffer")[0], dtype=np.uint8)
    return buffer.reshape(int(fmt["height"]), int(fmt["width"]), -1)[:, :, :3].copy()


def _colors(packed: list[int]) -> list[tuple[int, int, int]]:
    return [((c >> 24) & 255, (c >> 16) & 255, (c >> 8) & 255) for c in packed]


class _Canvas:
    """An RGB image with a camera: draws link_base points and segments into it."""

    def __init__(self, rgb: np.ndarray, camera: np.ndarray, k: np.ndarray) -> None:
        self.rgb, self._from_base, self._k = rgb, np.linalg.inv(camera), k

    def project(self, xyz: Any) -> np.ndarray:
        """(N, 3) link_base points -> (N, 2) pixels; NaN behind the camera."""
        p = np.asarray(xyz, dtype=float).reshape(-1, 3)
        local = (self._from_base[:3, :3] @ p.T).T + self._from_base[:3, 3]
        uv = (self._k @ local.T).T
        return uv[:, :2] / np.where(local[:, 2:] > NEAR, uv[:, 2:], np.nan)

    def dots(self, xyz: Any, color: tuple[int, int, int], radius: int = 1) -> None:
        """Draw each point as a square of side 2 * radius + 1 pixels."""
        h, w, _ = self.rgb.shape
        for u, v in self.project(xyz):
            if np.isfinite(u) and np.isfinite(v):
                u0, v0 = int(round(u)), int(round(v))
                rows = slice(max(0, v0 - radius), min(h, v0 + radius + 1))
                self.rgb[rows, max(0, u0 - radius):min(w, u0 + radius + 1)] = color

    def line(self, a: Any, b: Any, color: tuple[int, int, int], radius: int = 1) -> None:
        """Draw the segment a-b (link_base) by dots along its projection."""
        ends = self.project([a, b])
        if not np.isfinite(ends).all():
            return
        n = int(np.abs(ends[1] - ends[0]).max()) + 2
        along = np.linspace(0.0, 1.0, n)[:, None]
        pts = np.asarray(a, dtype=float) * (1 - along) + np.asarray(b, dtype=float) * along
        self.dots(pts, color, radius)


def render_frame(rrd: str | Path, png: str | Path, at: float | None = None) -> dict[str, Any]:
    """Write the still of ``rrd`` at sim time ``at`` (default: the last grasp search) to ``png``; describe it."""
    from frida_bt.backends.sim.snapshot import write_png
    from frida_bt.types import Pose

    rec = read_recording(rrd)
    candidates = rec.get("/world/grasping/candidates", [])
    if "/world/camera/image/rgb" not in rec:
        raise ValueError(f"{rrd}: no camera frame in this recording (it needs the sim backend)")
    first = rec["/world/camera/image/rgb"][0][0]
    if at is not None and at < first:
        raise ValueError(f"{rrd}: no camera frame at {at} s yet (the first is at {first:.3f} s)")
    t = at if at is not None else (candidates[-1][0] if candidates else rec["/world/camera/image/rgb"][-1][0])
    cam = rec["/world/camera"]
    camera = Pose(tuple(value_at(cam, t, "Transform3D:translation")[0]),
                  tuple(value_at(cam, t, "Transform3D:quaternion")[0]))
    k = np.array(value_at(rec["/world/camera/image"], t, "Pinhole:image_from_camera")[0]).reshape(3, 3).T
    canvas = _Canvas(_image(rec["/world/camera/image/rgb"], t), camera.matrix(), k)
    drawn: dict[str, Any] = {"t": t}
    cluster = value_at(rec.get("/world/perception/cluster", []), t, "Points3D:positions")
    if cluster is not None:
        canvas.dots(cluster[::3], (0, 220, 255), 0)
        drawn["cluster_points"] = len(cluster)
    for t_plan, comps in rec.get("/world/motion/planned", []):
        if t_plan >= t - 1e-9:
            strip = comps["LineStrips3D:strips"][0]
            for a, b in zip(strip, strip[1:], strict=False):
                canvas.line(a, b, (60, 140, 255), 0)
    arrows = [(comps, 1) for _, comps in candidates if _ is not None and _ <= t + 1e-9][-1:]
    tried = [comps for when, comps in rec.get("/world/grasping/tried", []) if when is not None and when >= t - 1e-9]
    arrows += [(tried[-1], 2)] if tried else []
    for comps, radius in arrows:
        for origin, vector, color in zip(comps["Arrows3D:origins"], comps["Arrows3D:vectors"],
                                         _colors(comps["Arrows3D:colors"]), strict=True):
            tip = np.add(origin, vector)
            canvas.line(origin, tip, color, radius)
            canvas.dots([tip], color, radius + 2)
    if candidates:
        drawn["grasps"] = len(arrows[0][0]["Arrows3D:origins"]) if arrows else 0
    if tried:
        drawn["tried"] = tried[-1]["outcome"][0]
    write_png(png, canvas.rgb)
    return drawn

