"""Synthetic RGB-D scenes by exact ray casting: tables, cylinders and boxes with labels.

Test and bench data for perception without a simulator: a pinhole camera
(ZED-like intrinsics) looks at a table top with objects standing on it; each
pixel gets the linear depth of the first surface it hits and the label of
that surface, so every point has ground truth.  Depth noise and dropout come
from an injected generator.  This is data generation, not perception.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from frida_bt.types import CameraIntrinsics, Pose

TABLE = 0
FLOOR = -2
BACKGROUND = -1


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder standing at z0 (metres)."""

    label: int
    x: float
    y: float
    radius: float
    height: float
    z0: float = 0.0


@dataclass(frozen=True)
class Box:
    """A box standing at z0 with its yaw about +z (metres, radians)."""

    label: int
    x: float
    y: float
    size: tuple[float, float, float]
    yaw: float = 0.0
    z0: float = 0.0


@dataclass(frozen=True)
class Scene:
    """A table top at ``top_z`` spanning ``table`` = (x0, y0, x1, y1), a floor, and objects."""

    shapes: tuple[Cylinder | Box, ...] = ()
    top_z: float = 0.0
    table: tuple[float, float, float, float] = (-0.75, -1.25, 0.75, -0.25)
    floor_z: float = -0.75
    names: dict[int, str] = field(default_factory=dict)


def zed_intrinsics(width: int = 1280, height: int = 720) -> CameraIntrinsics:
    """ZED 2-like pinhole intrinsics (fx ~ 530 px at 720p), principal point at the centre (OpenCV pixels)."""
    f = 530.0 * width / 1280.0
    return CameraIntrinsics(width, height, f, f, width / 2.0 - 0.5, height / 2.0 - 0.5)


def look_at(eye: tuple[float, float, float], target: tuple[float, float, float]) -> Pose:
    """Camera pose link_base <- camera_optical (z forward, x right, y down) looking at ``target``."""
    z = np.subtract(target, eye).astype(float)
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, :3] = np.column_stack([x, y, z])
    m[:3, 3] = eye
    return Pose.from_matrix(m)


def _plane_hit(o: np.ndarray, d: np.ndarray, z: float) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (z - o[2]) / d[:, 2]
    return np.where(t > 0, t, np.inf)


def _cylinder_hit(o: np.ndarray, d: np.ndarray, c: Cylinder) -> np.ndarray:
    ox, oy = o[0] - c.x, o[1] - c.y
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2 * (ox * d[:, 0] + oy * d[:, 1])
    disc = b * b - 4 * a * (ox * ox + oy * oy - c.radius ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
    z_side = o[2] + t_side * d[:, 2]
    side_ok = (disc >= 0) & (t_side > 0) & (z_side >= c.z0) & (z_side <= c.z0 + c.height)
    t_top = _plane_hit(o, d, c.z0 + c.height)
    top_xy = o[:2] + t_top[:, None] * d[:, :2]
    top_ok = np.isfinite(t_top) & (np.hypot(top_xy[:, 0] - c.x, top_xy[:, 1] - c.y) <= c.radius)
    return np.minimum(np.where(side_ok, t_side, np.inf), np.where(top_ok, t_top, np.inf))


def _box_hit(o: np.ndarray, d: np.ndarray, b: Box) -> np.ndarray:
    cy, sy = math.cos(b.yaw), math.sin(b.yaw)
    rot = np.array([[cy, sy, 0.0], [-sy, cy, 0.0], [0.0, 0.0, 1.0]])  # world -> box
    centre = np.array([b.x, b.y, b.z0 + b.size[2] / 2.0])
    lo_, d_ = rot @ (o - centre), d @ rot.T
    half = np.array(b.size) / 2.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-half - lo_) / d_, (half - lo_) / d_
    t_near = np.nanmax(np.minimum(t1, t2), axis=1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=1)
    return np.where((t_near <= t_far) & (t_near > 0), t_near, np.inf)


def _pixels_of(shape: Cylinder | Box, camera: np.ndarray, k: CameraIntrinsics) -> np.ndarray:
    """Flat indices of the pixels inside the image box of the shape's bounding box (all if it is behind)."""
    r = footprint_radius(shape)
    height = shape.height if isinstance(shape, Cylinder) else shape.size[2]
    corners = np.array([[shape.x + sx * r, shape.y + sy * r, shape.z0 + sz * height]
                        for sx in (-1, 1) for sy in (-1, 1) for sz in (0, 1)])
    cam = (corners - camera[:3, 3]) @ camera[:3, :3]
    if (cam[:, 2] <= 1e-3).any():
        return np.arange(k.width * k.height)
    u, v = k.fx * cam[:, 0] / cam[:, 2] + k.cx, k.fy * cam[:, 1] / cam[:, 2] + k.cy
    u0, u1 = int(np.clip(np.floor(u.min()) - 1, 0, k.width)), int(np.clip(np.ceil(u.max()) + 2, 0, k.width))
    v0, v1 = int(np.clip(np.floor(v.min()) - 1, 0, k.height)), int(np.clip(np.ceil(v.max()) + 2, 0, k.height))
    vv, uu = np.mgrid[v0:v1, u0:u1]
    return (vv * k.width + uu).ravel()


def render(scene: Scene, camera: Pose, intrinsics: CameraIntrinsics, rng: np.random.Generator | None = None,
           noise: float = 0.0, dropout: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Ray-cast the scene: (depth (H, W) metres, NaN where nothing is hit, labels (H, W) int32).

    ``noise`` is the depth noise std at 1 m (it grows with depth squared, as stereo does);
    ``dropout`` is the fraction of pixels set invalid.
    """
    h, w = intrinsics.height, intrinsics.width
    vv, uu = np.mgrid[0:h, 0:w]
    rays = np.stack([(uu.ravel() - intrinsics.cx) / intrinsics.fx,
                     (vv.ravel() - intrinsics.cy) / intrinsics.fy, np.ones(h * w)], axis=1)
    m = camera.matrix()
    d, o = rays @ m[:3, :3].T, m[:3, 3]
    t_table = _plane_hit(o, d, scene.top_z)
    hit = o[:2] + t_table[:, None] * d[:, :2]
    x0, y0, x1, y1 = scene.table
    on_table = (hit[:, 0] >= x0) & (hit[:, 0] <= x1) & (hit[:, 1] >= y0) & (hit[:, 1] <= y1)
    best = np.where(on_table, t_table, np.inf)
    labels = np.where(on_table, TABLE, BACKGROUND).astype(np.int32)
    floor = _plane_hit(o, d, scene.floor_z)
    labels[floor < best] = FLOOR
    best = np.minimum(best, floor)
    for shape in scene.shapes:
        idx = _pixels_of(shape, m, intrinsics)
        t = _cylinder_hit(o, d[idx], shape) if isinstance(shape, Cylinder) else _box_hit(o, d[idx], shape)
        closer = t < best[idx]
        labels[idx[closer]] = shape.label
        best[idx[closer]] = t[closer]
    depth = np.where(np.isfinite(best) & (best < 10.0), best, np.nan)  # linear depth: rays have z = 1
    labels[np.isnan(depth)] = BACKGROUND
    if rng is not None and noise > 0:
        depth = depth + rng.normal(0.0, 1.0, depth.shape) * noise * depth ** 2
    if rng is not None and dropout > 0:
        depth[rng.random(depth.shape) < dropout] = np.nan
    return depth.reshape(h, w), labels.reshape(h, w)


# --------------------------------------------------------------------------- scene generators

TABLE_STARE_EYE = (0.0, -0.25, 0.55)
"""A camera roughly where FRIDA's table_stare puts the ZED: above the near table edge."""


def _random_object(rng: np.random.Generator, label: int, x: float, y: float) -> Cylinder | Box:
    if rng.random() < 0.5:
        return Cylinder(label, x, y, float(rng.uniform(0.025, 0.045)), float(rng.uniform(0.06, 0.22)))
    size = (float(rng.uniform(0.04, 0.09)), float(rng.uniform(0.04, 0.09)), float(rng.uniform(0.05, 0.2)))
    return Box(label, x, y, size, float(rng.uniform(0, math.pi)))


def footprint_radius(shape: Cylinder | Box) -> float:
    """Radius of the smallest upright cylinder around the shape, metres."""
    return shape.radius if isinstance(shape, Cylinder) else 0.5 * math.hypot(shape.size[0], shape.size[1])


def tabletop_scene(rng: np.random.Generator, distractors: int = 3, gap: float = 0.02) -> tuple[Scene, int]:
    """A random table top: a target (label 1) and distractors, the first one ``gap`` metres away.

    Footprints are kept apart by at least ``gap`` (surface to surface for cylinders, bounding
    circle to bounding circle for boxes, so boxes may stand closer on some sides).
    """
    target = _random_object(rng, 1, float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.7, -0.5)))
    shapes: list[Cylinder | Box] = [target]
    for label in range(2, distractors + 2):
        for _ in range(100):
            anchor = shapes[0] if label == 2 else shapes[int(rng.integers(len(shapes)))]
            probe = _random_object(rng, label, 0.0, 0.0)
            r = footprint_radius(anchor) + footprint_radius(probe) + (gap if label == 2 else rng.uniform(gap, 0.2))
            a = rng.uniform(0, 2 * math.pi)
            x, y = anchor.x + r * math.cos(a), anchor.y + r * math.sin(a)
            cand = dataclasses.replace(probe, x=x, y=y)
            if all(math.hypot(x - s.x, y - s.y) >= footprint_radius(s) + footprint_radius(cand) + gap - 1e-9
                   for s in shapes) and -0.6 < x < 0.6 and -1.0 < y < -0.35:
                shapes.append(cand)
                break
    return Scene(tuple(shapes)), 1


CUTLERY = {
    # (handle length, handle width, handle thickness, head length, head width, head thickness), metres
    "fork": (0.11, 0.012, 0.004, 0.07, 0.025, 0.003),
    "spoon": (0.11, 0.012, 0.004, 0.06, 0.038, 0.008),
    "knife": (0.10, 0.016, 0.009, 0.11, 0.021, 0.003),
}


def cutlery(kind: str, label: int, x: float, y: float, yaw: float) -> tuple[tuple[Box, ...], tuple[float, float]]:
    """A fork, spoon or knife lying flat, centred at (x, y): its boxes and its handle's centre."""
    hl, hw, ht, bl, bw, bt = CUTLERY[kind]
    total = hl + bl
    ux, uy = math.cos(yaw), math.sin(yaw)
    hc = -total / 2 + hl / 2  # along the axis from the object centre; the handle is on the -axis side
    bc = total / 2 - bl / 2
    handle = Box(label, x + hc * ux, y + hc * uy, (hl, hw, ht), yaw)
    head = Box(label, x + bc * ux, y + bc * uy, (bl, bw, bt), yaw)
    return (handle, head), (x + hc * ux, y + hc * uy)
