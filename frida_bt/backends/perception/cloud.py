"""Cloud primitives shared by pick, place and flat-grasp perception.

Plain functions over ``(N, 3)`` float64 numpy arrays in link_base, so the same
code serves a sim render and a real ZED cloud.  open3d does what it is good
at (seeded RANSAC, DBSCAN); numpy does the rest, because a numpy voxel grid
keeps the point-to-voxel map that lets clusters be returned at full
resolution.  Arrays handed to open3d are always float64 and contiguous: a
float32 ``Vector3dVector`` is a hundred times slower.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from frida_bt.errors import BackendError
from frida_bt.types import CameraIntrinsics, Code, FailureKind, Pose

if TYPE_CHECKING:
    import open3d as o3d

Plane = tuple[float, float, float, float]


def o3d_module() -> o3d:
    """Import open3d lazily (it costs ~1 s) so ``import frida_bt`` stays light."""
    import open3d as o3d

    return o3d


def set_threads(threads: int) -> None:
    """Set open3d's worker thread count explicitly (RANSAC and DBSCAN scale with it)."""
    o3d_module().utility.set_max_threads(max(1, int(threads)))


def as_points(points: np.ndarray) -> np.ndarray:
    """Return ``points`` as a contiguous (N, 3) float64 array, rows kept as given.

    Rows are not filtered, so indices stay valid for the caller's array; a NaN row
    fails every comparison and so never falls inside a crop.
    """
    return np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))


def to_o3d(points: np.ndarray) -> o3d.geometry.PointCloud:
    """Wrap points in an open3d cloud (float64 contiguous, the fast path)."""
    o3d = o3d_module()
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.ascontiguousarray(points, dtype=np.float64)))


CHUNK = 16384
"""Rows per block in full-cloud passes: a block's temporaries stay in cache, which makes the
pass ~1.5x faster than whole-array numpy when other processes compete for memory bandwidth."""


def _box_mask(block: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    mask = (block[:, 0] >= lo[0]) & (block[:, 0] <= hi[0]) & (block[:, 1] >= lo[1]) & (block[:, 1] <= hi[1])
    mask &= (block[:, 2] >= lo[2]) & (block[:, 2] <= hi[2])
    return mask


def crop_indices(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Indices of points inside the axis-aligned box [lo, hi]."""
    parts = [np.flatnonzero(_box_mask(points[s:s + CHUNK], lo, hi)) + s for s in range(0, len(points), CHUNK)]
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)


def split_in_box(points: np.ndarray, lo: np.ndarray, hi: np.ndarray, plane: Plane,
                 band: float) -> tuple[np.ndarray, np.ndarray]:
    """Crop and classify in one blocked pass: indices of (table, standing) points inside [lo, hi].

    Table points lie within ``band`` of the plane, standing points higher; points below the
    plane are neither.  Fusing the crop with the height test avoids copying the crop.
    """
    normal, d = np.array(plane[:3]), plane[3]
    table, standing = [], []
    for s in range(0, len(points), CHUNK):
        block = points[s:s + CHUNK]
        idx = np.flatnonzero(_box_mask(block, lo, hi))
        h = block[idx] @ normal + d
        table.append(idx[np.abs(h) <= band] + s)
        standing.append(idx[h > band] + s)
    empty = np.zeros(0, dtype=np.int64)
    return (np.concatenate(table) if table else empty), (np.concatenate(standing) if standing else empty)


def voxel_grid(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Average points per cubic voxel of ``size`` metres.

    Returns:
        ``(centres, inverse)``: the (M, 3) voxel means and, for each input point,
        the index of its voxel, so voxel labels map back to the full cloud.
    """
    if len(points) == 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    # 21 bits per axis around a fixed origin (±6 km at 6 mm) packs a cell into one int64
    # without the min/max passes over the cloud that a data-dependent origin would need.
    cells = np.floor(points * (1.0 / size)).astype(np.int64) + (1 << 20)
    keys = (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    centres = np.empty((len(counts), 3))
    for axis in range(3):
        centres[:, axis] = np.bincount(inverse, weights=points[:, axis], minlength=len(counts)) / counts
    return np.ascontiguousarray(centres), inverse


def normalise_plane(model: np.ndarray) -> Plane:
    """Scale (a, b, c, d) to a unit normal with c > 0."""
    m = np.asarray(model, dtype=np.float64)
    m = m / np.linalg.norm(m[:3])
    if m[2] < 0:
        m = -m
    return (float(m[0]), float(m[1]), float(m[2]), float(m[3]))


def refine_plane(points: np.ndarray) -> Plane:
    """Least-squares plane through ``points`` (smallest principal axis as the normal)."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    normal = vt[2]
    return normalise_plane(np.append(normal, -normal @ centre))


def heights(points: np.ndarray, plane: Plane) -> np.ndarray:
    """Signed distance of each point above the plane (positive along +z side), metres."""
    a, b, c, d = plane
    return points @ np.array([a, b, c]) + d


def plane_z(plane: Plane, x: float | np.ndarray, y: float | np.ndarray) -> float | np.ndarray:
    """The plane's z under (x, y)."""
    a, b, c, d = plane
    return -(a * x + b * y + d) / c


def fit_horizontal_plane(points: np.ndarray, *, distance: float, max_tilt: float, iterations: int,
                         attempts: int, seed: int, max_z: float = math.inf) -> Plane:
    """Fit the largest near-horizontal plane by seeded RANSAC, refined by least squares.

    A candidate that tilts more than ``max_tilt`` from +z, or whose height at the cloud's
    centre is above ``max_z`` (the top of a box, not the table under it), is removed and
    the search repeats, up to ``attempts`` planes.

    Raises:
        BackendError: NO_PLANE when no acceptable plane is found.
    """
    o3d = o3d_module()
    remaining = points
    cos_tilt = math.cos(max_tilt)
    for attempt in range(attempts):
        if len(remaining) < 3:
            break
        model, inliers = _segment_plane(o3d, remaining, distance, iterations, int(seed) + attempt)
        inliers = np.asarray(inliers, dtype=np.int64)
        plane = normalise_plane(np.asarray(model))
        centre = remaining[inliers].mean(axis=0)
        if plane[2] >= cos_tilt and centre[2] <= max_z and len(inliers) >= 3:
            near = np.abs(heights(remaining, plane)) <= distance
            refined = refine_plane(remaining[near])
            return refined if refined[2] >= cos_tilt else plane
        keep = np.ones(len(remaining), dtype=bool)
        keep[inliers] = False
        remaining = np.ascontiguousarray(remaining[keep])
    raise BackendError(FailureKind.PERCEPTION, Code.NO_PLANE,
                       f"no plane within {math.degrees(max_tilt):.0f} deg of horizontal "
                       f"in {len(points)} points after {attempts} tries")


def _segment_plane(o3d: Any, points: np.ndarray, distance: float, iterations: int, seed: int) -> tuple[Any, Any]:
    """open3d's RANSAC on one thread: with several, the seeded trials draw in the order the threads are
    scheduled, and two processes at once (a loaded machine) fitted planes differing in the 4th digit."""
    threads = o3d.utility.get_max_threads()
    o3d.utility.set_max_threads(1)
    try:
        o3d.utility.random.seed(seed)
        return to_o3d(points).segment_plane(distance, 3, iterations)
    finally:
        o3d.utility.set_max_threads(threads)


def dbscan(points: np.ndarray, eps: float, min_points: int) -> np.ndarray:
    """DBSCAN labels (-1 noise) of ``points``; deterministic for a given cloud."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    labels = to_o3d(points).cluster_dbscan(eps=eps, min_points=min_points, print_progress=False)
    return np.asarray(labels, dtype=np.int64)


def deproject(depth: np.ndarray, intrinsics: CameraIntrinsics, camera_pose: Pose,
              roi: tuple[int, int, int, int] | None = None, max_depth: float = 3.0) -> np.ndarray:
    """Lift a linear depth image (or its ``roi`` = (u0, v0, u1, v1), inclusive) to link_base points.

    Pixel centres are at integer (u, v), as in OpenCV and ZED intrinsics (cx ~ W/2 - 0.5).
    Invalid pixels (NaN, non-positive, beyond ``max_depth``, the sim's far plane) are dropped.
    """
    h, w = depth.shape
    u0, v0, u1, v1 = roi if roi is not None else (0, 0, w - 1, h - 1)
    u0, v0 = max(0, int(u0)), max(0, int(v0))
    u1, v1 = min(w - 1, int(u1)), min(h - 1, int(v1))
    z = np.asarray(depth[v0:v1 + 1, u0:u1 + 1], dtype=np.float64)
    vv, uu = np.mgrid[v0:v1 + 1, u0:u1 + 1]
    ok = np.isfinite(z) & (z > 0) & (z < max_depth)
    z, uu, vv = z[ok], uu[ok], vv[ok]
    cam = np.stack([(uu - intrinsics.cx) * z / intrinsics.fx, (vv - intrinsics.cy) * z / intrinsics.fy, z], axis=1)
    m = camera_pose.matrix()
    return np.ascontiguousarray(cam @ m[:3, :3].T + m[:3, 3])


def organised_points(depth: np.ndarray, intrinsics: CameraIntrinsics, camera_pose: Pose) -> np.ndarray:
    """Lift a whole depth image to (H*W, 3) link_base points in pixel order; invalid pixels are NaN rows."""
    h, w = depth.shape
    vv, uu = np.mgrid[0:h, 0:w]
    z = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan).astype(np.float64).ravel()
    cam = np.stack([(uu.ravel() - intrinsics.cx) * z / intrinsics.fx, (vv.ravel() - intrinsics.cy) * z / intrinsics.fy,
                    z], axis=1)
    m = camera_pose.matrix()
    return np.ascontiguousarray(cam @ m[:3, :3].T + m[:3, 3])
