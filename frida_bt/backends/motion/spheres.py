"""Spheres that contain geometry: the broad phase's building blocks, and distance helpers.

The exact collision model is coal convex hulls (``collision.py``); checking
every pair of every state with coal costs 50-100 us per state, and a plan
checks hundreds of states.  Spheres that **contain** the hulls, tested for a
whole batch of states in numpy, say which pairs cannot touch; a pair whose
spheres are apart is certainly free under the hull model too.

* :func:`bounding_sphere`: a near-minimal sphere around a hull's vertices (a
  ball containing the vertices contains their convex hull), used for the arm.
* :func:`cover_halfspaces` / :func:`cover_box`: several spheres covering a
  convex solid, used for attached boxes and cylinders.  Why it is
  conservative: a grid of spacing ``h`` keeps the points whose half-space
  violation is at most ``h*sqrt(3)/2``, so every point of the solid lies within
  that distance of a kept point; the kept points are clustered (k-means from
  an even split along the principal axis) and each radius is the farthest
  member plus ``h*sqrt(3)/2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SphereSet:
    """Spheres rigidly attached to arm joints.

    Attributes:
        joint: (S,) index 0..6 of the parent joint (0 = fixed base, i = joint i).
        owner: (S,) index of the geometry each sphere covers.
        centres: (S, 3) centres in the parent joint frame, metres.
        radii: (S,) radii, metres.
    """

    joint: np.ndarray
    owner: np.ndarray
    centres: np.ndarray
    radii: np.ndarray

    @staticmethod
    def concat(sets: list[SphereSet]) -> SphereSet:
        """Join several sets into one (owners are kept as given)."""
        return SphereSet(
            np.concatenate([s.joint for s in sets]).astype(int),
            np.concatenate([s.owner for s in sets]).astype(int),
            np.concatenate([s.centres for s in sets]).reshape(-1, 3),
            np.concatenate([s.radii for s in sets]),
        )


def cover_halfspaces(normals: np.ndarray, offsets: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     n_spheres: int, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Cover the convex solid ``{x : normals @ x + offsets <= 0}`` (coal's convention) with spheres containing it.

    Args:
        normals: (F, 3) unit outward normals.
        offsets: (F,) plane offsets, metres (a point x is inside when n.x + offset <= 0).
        lo: AABB lower corner, metres.
        hi: AABB upper corner, metres.
        n_spheres: how many spheres.
        spacing: grid spacing h, metres (smaller = tighter and slower to build).

    Returns:
        ``(centres (K, 3), radii (K,))`` in the hull's frame, metres.
    """
    slack = spacing * np.sqrt(3.0) / 2.0
    axes = [np.arange(lo[i] - spacing, hi[i] + 2 * spacing, spacing) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    keep = (grid @ normals.T + offsets).max(axis=1) <= slack
    pts = grid[keep]
    centres = _kmeans(pts, min(n_spheres, len(pts)))
    label = np.argmin(((pts[:, None, :] - centres[None]) ** 2).sum(-1), axis=1)
    radii = np.zeros(len(centres))
    for k in range(len(centres)):
        member = pts[label == k]
        if len(member):
            radii[k] = np.sqrt(((member - centres[k]) ** 2).sum(-1).max())
    used = radii > 0
    return centres[used], radii[used] + slack


def bounding_sphere(points: np.ndarray, iterations: int = 200) -> tuple[np.ndarray, float]:
    """Return a near-minimal sphere containing ``points`` (and so their convex hull).

    Badoiu-Clarkson: step the centre towards the farthest point with shrinking
    steps; the radius is then the exact farthest distance, so containment holds
    whatever the centre.

    Args:
        points: (N, 3) points, metres.
        iterations: centre updates.

    Returns:
        ``(centre (3,), radius)``, metres.
    """
    centre = (points.min(axis=0) + points.max(axis=0)) / 2.0
    for k in range(1, iterations + 1):
        far = points[np.argmax(((points - centre) ** 2).sum(-1))]
        centre = centre + (far - centre) / (k + 1)
    return centre, float(np.sqrt(((points - centre) ** 2).sum(-1).max()))


def cover_box(half: np.ndarray, n_spheres: int, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Cover an axis-aligned box of half sizes ``half`` (metres) centred at the origin."""
    normals = np.vstack([np.eye(3), -np.eye(3)])
    offsets = -np.concatenate([half, half])
    return cover_halfspaces(normals, offsets, -half, half, n_spheres, spacing)


def _kmeans(pts: np.ndarray, k: int, iterations: int = 12) -> np.ndarray:
    """Deterministic k-means: start evenly along the principal axis, then Lloyd steps."""
    mean = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - mean, full_matrices=False)
    t = (pts - mean) @ vt[0]
    order = np.argsort(t)
    centres = np.stack([pts[chunk].mean(axis=0) for chunk in np.array_split(order, k)])
    for _ in range(iterations):
        label = np.argmin(((pts[:, None, :] - centres[None]) ** 2).sum(-1), axis=1)
        for j in range(k):
            member = pts[label == j]
            if len(member):
                centres[j] = member.mean(axis=0)
    return centres


def world_centres(placements: np.ndarray, spheres: SphereSet) -> np.ndarray:
    """Place sphere centres in link_base for a batch of joint placements.

    Args:
        placements: (N, 7, 4, 4) link_base <- joint frame, index 0 the identity (fixed base).
        spheres: the spheres to place.

    Returns:
        (N, S, 3) centres, metres.
    """
    per_sphere = placements[:, spheres.joint, :3, :]  # (N, S, 3, 4)
    return (per_sphere[..., :3] @ spheres.centres[:, :, None])[..., 0] + per_sphere[..., 3]


def box_distance(centres: np.ndarray, inv_pose: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Distance from points to a solid oriented box (0 inside).

    Args:
        centres: (..., 3) points in link_base, metres.
        inv_pose: 4x4 box <- link_base.
        half: (3,) half sizes, metres.

    Returns:
        (...) distances, metres.
    """
    local = centres @ inv_pose[:3, :3].T + inv_pose[:3, 3]
    excess = np.maximum(np.abs(local) - half, 0.0)
    return np.sqrt((excess**2).sum(-1))
