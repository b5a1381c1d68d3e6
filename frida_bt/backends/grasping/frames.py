"""Cloud preparation, surface normals and Darboux frames (GPD steps 1-3).

Data flow: the cluster's object points are voxelised (GPD's ``voxel_size``),
normals are estimated with open3d's hybrid KD-tree search and oriented away
from the object's centroid (the cluster carries no viewpoint); sample points
are drawn with the injected generator; and at each sample a local reference
frame is fitted to the *normals* within ``nn_radius``, as GPD's
``frame_estimator`` does: the eigenvector of the normals' scatter matrix with
the largest eigenvalue is the averaged normal, the one with the smallest is
the minor principal-curvature axis (a cylinder's axis), and their cross
product is the binormal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class SurfaceFrames:
    """Darboux frames at sampled points (all arrays float64, metres).

    ``normal``, ``binormal`` and ``axis`` are (S, 3) unit vectors forming a
    right-handed frame (normal x binormal = axis); ``normal`` points out of the surface.
    """

    points: np.ndarray
    normal: np.ndarray
    binormal: np.ndarray
    axis: np.ndarray


def voxelise(points: np.ndarray, voxel: float) -> np.ndarray:
    """Return one point (the mean) per occupied cubic voxel of side ``voxel`` metres.

    The output order is that of the sorted voxel keys, so it does not depend on
    the input order of points (same cloud, same result).
    """
    pts = np.asarray(points, dtype=np.float64)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if voxel <= 0.0 or len(pts) == 0:
        return pts
    keys = np.floor(pts / voxel).astype(np.int64)
    _, inverse, counts = np.unique(_row_keys(keys), return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse, pts)
    return sums / counts[:, None]


def _row_keys(keys: np.ndarray) -> np.ndarray:
    """One int64 per (N, 3) integer row, ordered as the rows are lexicographically (a mixed radix over their span).

    ``np.unique(keys, axis=0)`` would sort the rows as structured values, which holds the
    GIL for the whole sort (several milliseconds for a scene's cloud) and is slower; a
    1-D int64 sort releases it.  Rows too spread out for one int64 keep ``axis=0``'s order
    through a stable lexicographic sort instead.
    """
    shifted = keys - keys.min(axis=0)
    span = shifted.max(axis=0) + 1
    if float(span[0]) * float(span[1]) * float(span[2]) < 2.0**62:
        return (shifted[:, 0] * span[1] + shifted[:, 1]) * span[2] + shifted[:, 2]
    order = np.lexsort((keys[:, 2], keys[:, 1], keys[:, 0]))
    row = np.empty(len(keys), dtype=np.int64)
    row[order] = np.cumsum(np.r_[True, (np.diff(keys[order], axis=0) != 0).any(axis=1)]) - 1
    return row


def estimate_normals(points: np.ndarray, radius: float, max_nn: int = 30) -> np.ndarray:
    """Return unit normals (N, 3) of ``points``, oriented away from their centroid.

    Args:
        points: (N, 3) float64 object points, metres.
        radius: neighbourhood radius of the PCA fit, metres.
        max_nn: at most this many neighbours per fit.
    """
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.ascontiguousarray(points, dtype=np.float64)))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    normals = np.asarray(pcd.normals, dtype=np.float64)
    # The camera position is not in the cluster; for the convex-ish household
    # objects we grasp, "away from the centroid" is the outward side.
    outward = points - points.mean(axis=0)
    flip = np.einsum("ij,ij->i", normals, outward) < 0.0
    normals[flip] *= -1.0
    return normals


def sample_indices(points: np.ndarray, plane: tuple[float, float, float, float], count: int,
                   min_height: float, rng: np.random.Generator, exclude: np.ndarray | None = None) -> np.ndarray:
    """Draw up to ``count`` distinct point indices at least ``min_height`` above the plane.

    GPD's ``sample_above_plane``: samples on the table would only yield grasps
    that the table check rejects.  Indices in ``exclude`` (an earlier round's) are not drawn.
    """
    height = signed_height(points, plane)
    eligible = np.flatnonzero(height >= min_height)
    if exclude is not None and len(exclude):
        eligible = np.setdiff1d(eligible, exclude, assume_unique=True)
    if len(eligible) <= count:
        return eligible
    return np.sort(rng.choice(eligible, size=count, replace=False))


def signed_height(points: np.ndarray, plane: tuple[float, float, float, float]) -> np.ndarray:
    """Return each point's signed distance above ``plane`` (a, b, c, d), metres."""
    a, b, c, d = plane
    n = np.array([a, b, c], dtype=np.float64)
    norm = float(np.linalg.norm(n))
    return (points @ n + d) / norm


def darboux_frames(points: np.ndarray, normals: np.ndarray, sample_idx: np.ndarray,
                   nn_radius: float) -> SurfaceFrames:
    """Fit a Darboux frame at each sample from the normals within ``nn_radius``.

    Vectorised: one (S, N) distance matrix, one matrix product for the S
    scatter matrices, one batched ``eigh``.
    """
    samples = points[sample_idx]
    d2 = ((samples[:, None, :] - points[None, :, :]) ** 2).sum(axis=-1)
    weights = (d2 <= nn_radius * nn_radius).astype(np.float64)
    outer = (normals[:, :, None] * normals[:, None, :]).reshape(len(points), 9)
    # einsum, not @: a BLAS call here spawns threads that thrash on a busy 2-core machine.
    scatter = np.einsum("sn,nk->sk", weights, outer).reshape(-1, 3, 3)
    _, vecs = np.linalg.eigh(scatter)  # eigenvalues ascending
    normal = vecs[:, :, 2]
    axis = vecs[:, :, 0]
    flip = np.einsum("ij,ij->i", normal, normals[sample_idx]) < 0.0
    normal[flip] *= -1.0
    binormal = np.cross(axis, normal)
    binormal /= np.linalg.norm(binormal, axis=1, keepdims=True)
    axis = np.cross(normal, binormal)
    return SurfaceFrames(points=samples, normal=normal, binormal=binormal, axis=axis)
