"""Synthetic object clusters for grasp tests and the latency bench (data, not grasping).

Surfaces of boxes, upright cylinders and spheres standing on a table plane
z = 0 in link_base, sampled uniformly by area, optionally only the part a
camera at ``viewpoint`` sees (normal facing it), with Gaussian noise.  The
scene cloud adds the table top around the object.  All randomness comes from
the generator passed in.
"""

from __future__ import annotations

import numpy as np

from frida_bt.types import Cluster

TABLE_PLANE = (0.0, 0.0, 1.0, 0.0)
DEFAULT_VIEW = (0.0, 0.0, 0.75)
"""Roughly where FRIDA's eye-in-hand camera is at table_stare, above the arm base."""


def box_surface(size: tuple[float, float, float], count: int,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Return ``count`` points and outward normals on a box's faces (bottom excluded), box frame."""
    sx, sy, sz = size
    faces = [  # (normal axis, sign, area); the bottom face rests on the table
        (0, 1, sy * sz), (0, -1, sy * sz), (1, 1, sx * sz), (1, -1, sx * sz), (2, 1, sx * sy)]
    areas = np.array([f[2] for f in faces])
    which = rng.choice(len(faces), size=count, p=areas / areas.sum())
    u = rng.uniform(-0.5, 0.5, size=(count, 3)) * np.array(size)
    u[:, 2] += sz / 2.0
    normals = np.zeros((count, 3))
    for k, (axis, sign, _) in enumerate(faces):
        sel = which == k
        u[sel, axis] = sign * size[axis] / 2.0 + (sz / 2.0 if axis == 2 else 0.0)
        normals[sel, axis] = sign
    return u, normals


def cylinder_surface(radius: float, height: float, count: int, rng: np.random.Generator
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Return points and normals on an upright cylinder's side and top cap."""
    side, cap = 2 * np.pi * radius * height, np.pi * radius**2
    on_cap = rng.uniform(size=count) < cap / (side + cap)
    theta = rng.uniform(0, 2 * np.pi, size=count)
    r = np.where(on_cap, radius * np.sqrt(rng.uniform(size=count)), radius)
    z = np.where(on_cap, height, rng.uniform(0, height, size=count))
    pts = np.stack([r * np.cos(theta), r * np.sin(theta), z], axis=1)
    normals = np.where(on_cap[:, None], [0.0, 0.0, 1.0], np.stack([np.cos(theta), np.sin(theta), 0 * theta], 1))
    return pts, normals


def tube_surface(radius: float, height: float, wall: float, count: int, rng: np.random.Generator
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Return points and normals of an open-top container (a cup, a mug's body): outside, inside, rim, floor."""
    inner = radius - wall
    areas = np.array([2 * np.pi * radius * height, 2 * np.pi * inner * height,
                      np.pi * (radius**2 - inner**2), np.pi * inner**2])
    part = rng.choice(4, size=count, p=areas / areas.sum())
    theta = rng.uniform(0.0, 2.0 * np.pi, count)
    radial = np.stack([np.cos(theta), np.sin(theta), np.zeros(count)], axis=1)
    up = np.tile([0.0, 0.0, 1.0], (count, 1))
    ring = np.sqrt(rng.uniform(inner**2, radius**2, count))
    disc = inner * np.sqrt(rng.uniform(0.0, 1.0, count))
    r = np.choose(part, [np.full(count, radius), np.full(count, inner), ring, disc])
    z = np.choose(part, [rng.uniform(0.0, height, count), rng.uniform(wall, height, count), np.full(count, height),
                         np.full(count, wall)])
    pts = radial * r[:, None] + up * z[:, None]
    normals = np.choose(part[:, None], [radial, -radial, up, up])
    return pts, normals


def sphere_surface(radius: float, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Return points and normals on a sphere resting on the table (above z = 0.5 cm)."""
    v = rng.normal(size=(count * 2, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v = v[(v[:, 2] * radius + radius) > 0.005][:count]
    return v * radius + [0.0, 0.0, radius], v


def make_cluster(shape: str, dims: tuple[float, ...], position: tuple[float, float], rng: np.random.Generator, *,
                 count: int = 5000, noise: float = 0.001, yaw: float = 0.0,
                 viewpoint: tuple[float, float, float] | None = DEFAULT_VIEW, table_points: int = 3000,
                 label: str = "") -> Cluster:
    """Return a cluster of ``shape`` ('box' (sx, sy, sz), 'cylinder' (r, h),
    'tube' (r, h, wall): an open-top container, 'sphere' (r,)) at ``position``.

    With a viewpoint, about ``count`` points remain after dropping the faces that
    the camera does not see.
    """
    draw = count * 3 if viewpoint is not None else count
    if shape == "box":
        pts, normals = box_surface((dims[0], dims[1], dims[2]), draw, rng)
    elif shape == "cylinder":
        pts, normals = cylinder_surface(dims[0], dims[1], draw, rng)
    elif shape == "tube":
        pts, normals = tube_surface(dims[0], dims[1], dims[2], draw, rng)
    elif shape == "sphere":
        pts, normals = sphere_surface(dims[0], draw, rng)
    else:
        raise ValueError(f"unknown synthetic shape '{shape}'; known: box, cylinder, tube, sphere")
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    pts = pts @ rot.T + [position[0], position[1], 0.0]
    normals = normals @ rot.T
    if viewpoint is not None:
        seen = np.einsum("ij,ij->i", normals, np.asarray(viewpoint) - pts) > 0.0
        pts = pts[seen][:count]
    pts = pts + rng.normal(scale=noise, size=pts.shape)
    table = _table_patch(pts, table_points, noise, rng)
    return Cluster(label=label or shape, points=pts, plane=TABLE_PLANE, others=np.zeros((0, 3)),
                   scene_points=np.concatenate([pts, table]))


def _table_patch(pts: np.ndarray, count: int, noise: float, rng: np.random.Generator) -> np.ndarray:
    """Table points in a square around the object's footprint, minus the footprint itself."""
    lo, hi = pts[:, :2].min(axis=0) - 0.12, pts[:, :2].max(axis=0) + 0.12
    xy = rng.uniform(lo, hi, size=(count * 2, 2))
    inner_lo, inner_hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
    outside = ~((xy >= inner_lo) & (xy <= inner_hi)).all(axis=1)
    xy = xy[outside][:count]
    return np.concatenate([xy, rng.normal(scale=noise, size=(len(xy), 1))], axis=1)


LIBRARY = {
    "bottle": ("cylinder", (0.033, 0.20)),
    "can": ("cylinder", (0.033, 0.12)),
    "cup": ("cylinder", (0.036, 0.10)),
    "box": ("box", (0.05, 0.09, 0.12)),
    "ball": ("sphere", (0.035,)),
}
"""Synthetic stand-ins for the latency bench: name -> (shape, dims), metres."""
