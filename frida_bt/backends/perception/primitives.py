"""Collision primitives from clusters: the table box, fitted boxes and cylinders, voxel spheres.

An eye-in-hand camera sees the front and top of an object, never its back
or its foot.  A fitted primitive therefore stands on the table plane (the
foot is filled in) and, for a cylinder, completes the circle from the
visible arc; FRIDA's voxel spheres only cover what was seen.  The measured
comparison is in docs/perception.md.
"""

from __future__ import annotations

import math

import numpy as np

from frida_bt.backends.perception.cloud import Plane, heights, plane_z
from frida_bt.types import CollisionObject, Pose


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def table_box(points: np.ndarray, plane: Plane, thickness: float, object_id: str = "table") -> CollisionObject:
    """An axis-aligned box over the table points' xy extent, its top face on the plane."""
    lo, hi = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
    cx, cy = (lo + hi) / 2.0
    top = float(plane_z(plane, cx, cy))
    pose = Pose((float(cx), float(cy), top - thickness / 2.0))
    return CollisionObject(object_id, "box", pose, (float(hi[0] - lo[0]), float(hi[1] - lo[1]), thickness))


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _outside_octagon(pts: np.ndarray) -> np.ndarray:
    """Mask of the points not strictly inside the polygon of their extremes along x, y and both
    diagonals (Akl-Toussaint): every hull vertex is among them."""
    x, y = pts[:, 0], pts[:, 1]
    # the extremes in the order of their directions' angles (0, 45, ..., 315 deg): counter-clockwise
    corners = pts[[np.argmax(x), np.argmax(x + y), np.argmax(y), np.argmax(y - x),
                   np.argmin(x), np.argmin(x + y), np.argmin(y), np.argmax(x - y)]]
    corners = corners[np.any(corners != np.roll(corners, -1, axis=0), axis=1)]  # one of each repeated corner
    if len(corners) < 3:
        return np.ones(len(pts), dtype=bool)
    inside = np.ones(len(pts), dtype=bool)
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        inside &= (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) > 0.0
    return ~inside


def _hull(xy: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (Andrew's monotone chain), counter-clockwise."""
    pts = np.unique(xy, axis=0)
    if len(pts) < 3:
        return pts
    # The chain is a Python loop over every point (a 3000-point box cluster: 10-20 ms); the points
    # strictly inside the octagon of extremes are no vertex of it, and dropping them (most of a
    # cluster seen from above) leaves the same hull, vertex for vertex.
    pts = pts[_outside_octagon(pts)]

    def half(seq: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-1] - out[-2], p - out[-2]) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def min_area_rect(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Smallest rectangle around 2-D points: (centre, full sizes, yaw of its first side)."""
    hull = _hull(xy)
    if len(hull) < 3:
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        return (lo + hi) / 2.0, hi - lo, 0.0
    edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
    angles = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), math.pi / 2))
    best = (math.inf, np.zeros(2), np.zeros(2), 0.0)
    for a in angles:
        c, s = math.cos(a), math.sin(a)
        local = hull @ np.array([[c, -s], [s, c]])
        lo, hi = local.min(axis=0), local.max(axis=0)
        area = float(np.prod(hi - lo))
        if area < best[0]:
            centre = np.array([[c, -s], [s, c]]) @ ((lo + hi) / 2.0)
            best = (area, centre, hi - lo, float(a))
    return best[1], best[2], best[3]


def fit_box(points: np.ndarray, plane: Plane, object_id: str, pad: float) -> CollisionObject:
    """A yaw-oriented box from the table plane to the cluster's top, padded on every side."""
    centre, size, yaw = min_area_rect(points[:, :2])
    top = float(heights(points, plane).max())
    base = float(plane_z(plane, centre[0], centre[1]))
    dims = (float(size[0]) + 2 * pad, float(size[1]) + 2 * pad, top + pad)
    pose = Pose((float(centre[0]), float(centre[1]), base + (top + pad) / 2.0), _yaw_quat(yaw))
    return CollisionObject(object_id, "box", pose, dims)


def fit_circle(xy: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Algebraic (Kasa) circle fit: (centre, radius, rms radial residual), metres."""
    a = np.column_stack([2 * xy, np.ones(len(xy))])
    b = (xy ** 2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    centre = sol[:2]
    radius = math.sqrt(max(float(sol[2] + centre @ centre), 0.0))
    residual = float(np.sqrt(np.mean((np.linalg.norm(xy - centre, axis=1) - radius) ** 2)))
    return centre, radius, residual


WALL_SHARE = 0.6
"""The side wall is judged on the lower part of the object, below this share of its height."""


def _wall(points: np.ndarray, plane: Plane) -> np.ndarray:
    """xy of the side-wall points: the lower ``WALL_SHARE`` of the object, and more than 1 cm below its top.

    Below the top, so the cap's disc is left out; low, so a bottle's neck (a third of its
    radius) is too: with the neck, a bottle's circle fit came out at 2.6 cm for its 3.25 cm
    and a 22 % residual, so it was boxed, and the box corners of neighbours 1.5 cm apart
    overlapped and refused every lift; on the lower 60 % it fits 3.29 cm at 1 %.
    """
    h = heights(points, plane)
    return points[(h < h.max() - 0.01) & (h < WALL_SHARE * h.max()), :2]


def fit_cylinder(points: np.ndarray, plane: Plane, object_id: str, pad: float) -> CollisionObject:
    """A vertical cylinder from the table plane up, its circle fitted to the visible wall arc."""
    wall = _wall(points, plane)
    centre, radius, _ = fit_circle(wall if len(wall) >= 10 else points[:, :2])
    top = float(heights(points, plane).max())
    base = float(plane_z(plane, centre[0], centre[1]))
    pose = Pose((float(centre[0]), float(centre[1]), base + (top + pad) / 2.0))
    return CollisionObject(object_id, "cylinder", pose, (radius + pad, top + pad))


def looks_round(points: np.ndarray, plane: Plane) -> bool:
    """Whether the cluster's side wall is a circle arc rather than flat box faces.

    Round when a circle fits the wall tightly (rms < 4 % of the radius; measured: cylinders
    0.2–0.8 %, box faces 10–14 %) and its radius is
    no bigger than the cluster's extent allows (a flat face fits a huge circle).
    """
    wall = _wall(points, plane)
    if len(wall) < 20:
        return False
    _, radius, residual = fit_circle(wall)
    extent = float(np.linalg.norm(points[:, :2].max(axis=0) - points[:, :2].min(axis=0)))
    return 0.0 < radius <= 0.75 * extent + 0.01 and residual < 0.04 * radius


def voxel_spheres(points: np.ndarray, voxel: float, radius: float, prefix: str) -> tuple[CollisionObject, ...]:
    """FRIDA's object primitives: one sphere of ``radius`` per occupied ``voxel`` cell."""
    cells = np.unique(np.floor(points / voxel).astype(np.int64), axis=0)
    centres = (cells + 0.5) * voxel
    return tuple(CollisionObject(f"{prefix}{i}", "sphere", Pose(tuple(float(v) for v in c)), (radius,))
                 for i, c in enumerate(centres))


def object_primitives(points: np.ndarray, plane: Plane, object_id: str, kind: str, pad: float,
                      sphere_voxel: float) -> tuple[CollisionObject, ...]:
    """Primitives for one cluster: 'box', 'cylinder', 'auto' (cylinder when round) or 'spheres'."""
    if kind == "spheres":
        return voxel_spheres(points, sphere_voxel, sphere_voxel / 2.0, f"{object_id}_")
    if kind == "cylinder" or (kind == "auto" and looks_round(points, plane)):
        return (fit_cylinder(points, plane, object_id, pad),)
    return (fit_box(points, plane, object_id, pad),)
