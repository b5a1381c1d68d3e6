"""Look at a scene: a PNG of the eye-in-hand view beside a third-person view, and the scene as JSON.

``frida-bt scene NAME --seed N --snapshot out.png`` calls :func:`snapshot`.
The PNG writer is a few lines of zlib (no imaging dependency).
"""

from __future__ import annotations

import json
import math
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from .geometry import transform
from .world import SimConfig, SimWorld

THIRD_PERSON_EYE = (0.95, -0.05, 0.70)
THIRD_PERSON_TARGET = (0.0, -0.42, 0.18)
"""Where the third-person view looks from and at (link_base, metres): beside the arm, over the table."""


def snapshot_scene(scene: str, seed: int, png_path: str | None, json_path: str | None,
                   width: int = 640, height: int = 480) -> dict[str, Any]:
    """Build ``scene`` with ``seed``; write the PNG and/or JSON; return the scene description.

    Args:
        scene: a packaged scene name or a YAML path.
        seed: the layout seed.
        png_path: where to write the side-by-side PNG (camera view | third-person view), or None.
        json_path: where to write the description as JSON, or None.
        width: camera image width, pixels.
        height: camera image height, pixels.

    Returns:
        The description: scene, seed, table, shelf, objects with poses, visible detections, camera pose.
    """
    with SimWorld(SimConfig(scene=scene, seed=seed, camera_width=width, camera_height=height)) as world:
        frame = world.camera.capture()
        data = describe(world)
        data["visible"] = [{"label": d.label, "point": _round(d.point.xyz), "score": d.score, "bbox": list(d.bbox)}
                           for d in world.detector.detect_all(frame)]
        if png_path:
            rgb, _, _, _ = world.camera.render(look_at(THIRD_PERSON_EYE, THIRD_PERSON_TARGET))
            gap = np.full((frame.rgb.shape[0], 8, 3), 40, np.uint8)
            write_png(png_path, np.concatenate([frame.rgb, gap, rgb], axis=1))
            data["png"] = str(png_path)
    if json_path:
        Path(json_path).write_text(json.dumps(data, indent=2) + "\n")
    return data


def snapshot(name: str, seed: int = 0, png: str | Path | None = None) -> dict[str, Any]:
    """Return the description of scene ``name`` and write the PNG to ``png`` (the CLI's entry point)."""
    return snapshot_scene(name, seed, str(png) if png else None, None)


def describe(world: SimWorld) -> dict[str, Any]:
    """Return the world's scene as plain JSON data (ground truth)."""
    objects = {}
    for name, obj in world.objects.items():
        pose = obj.pose()
        x, y, z, w = pose.orientation
        objects[name] = {"kind": obj.spec.kind, "label": obj.label, "position": _round(pose.position),
                         "orientation": _round(pose.orientation),
                         "yaw": round(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)), 4),
                         "shape": obj.shape, "dimensions": list(obj.dimensions), "mass": obj.mass}
    t = world.table
    shelf = None if world.shelf is None else {"centre": list(world.shelf.centre), "size": list(world.shelf.size),
                                              "levels": list(world.shelf.levels)}
    cam = world.frame_pose("camera_optical")
    return {"scene": world.layout.name, "seed": world.layout.seed, "target": world.target,
            "table": {"centre": list(t.centre), "size": list(t.size), "top_z": t.top_z}, "shelf": shelf,
            "objects": objects, "joints": _round(world.arm.joints()),
            "camera": {"position": _round(cam.position), "orientation": _round(cam.orientation),
                       "width": world.camera.intrinsics.width, "height": world.camera.intrinsics.height}}


def look_at(eye: tuple[float, float, float], target: tuple[float, float, float]) -> np.ndarray:
    """Return link_base <- camera_optical for a camera at ``eye`` looking at ``target`` with world z up."""
    z = np.subtract(target, eye)
    z = z / np.linalg.norm(z)
    x = np.cross(z, (0.0, 0.0, 1.0))
    x = x / np.linalg.norm(x)
    return transform(eye, np.column_stack([x, np.cross(z, x), z]))


def write_png(path: str | Path, rgb: np.ndarray) -> None:
    """Write an (H, W, 3) uint8 image as an 8-bit RGB PNG."""
    height, width = rgb.shape[:2]
    data = np.ascontiguousarray(rgb, dtype=np.uint8)
    raw = b"".join(b"\x00" + data[row].tobytes() for row in range(height))  # filter type 0 per row

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    Path(path).write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6))
                           + chunk(b"IEND", b""))


def _round(values: Any, digits: int = 4) -> list[float]:
    return [round(float(v), digits) for v in values]
