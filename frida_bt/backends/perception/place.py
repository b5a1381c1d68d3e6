"""Place perception: the support surface at a requested height, and what stands on it.

FRIDA's PlacePerceptionService (RemovePlane with z in table_height ±
tolerance, largest Euclidean cluster of the plane inliers).  Ours also
returns the points standing on the surface as ``obstacles``, so the heatmap
knows where objects are instead of guessing from holes in the table cloud.
"""

from __future__ import annotations

import numpy as np

from frida_bt.backends.perception.cloud import as_points, dbscan, fit_horizontal_plane, heights, plane_z, voxel_grid
from frida_bt.backends.perception.config import PlaceConfig
from frida_bt.errors import BackendError
from frida_bt.types import Code, FailureKind, PlaceRequest, PlaneCloud

DEFAULT_TOLERANCE = 0.05
"""Height tolerance when a request gives a table height but no tolerance, metres."""


def height_window(request: PlaceRequest, config: PlaceConfig) -> tuple[float, float]:
    """The z range searched for the surface: FRIDA's table_height ± tolerance, or the default window."""
    if request.table_height <= 0.0 and request.table_height_tolerance <= 0.0:
        return config.min_height, config.max_height
    tol = request.table_height_tolerance if request.table_height_tolerance > 0 else DEFAULT_TOLERANCE
    return request.table_height - tol, request.table_height + tol


def _largest_patch(centres: np.ndarray, voxel: float) -> np.ndarray:
    """Mask of the largest connected patch of plane voxels (FRIDA keeps the largest cluster)."""
    labels = dbscan(centres, 1.8 * voxel, 3)
    if not len(labels) or labels.max() < 0:
        return np.ones(len(centres), dtype=bool)
    return labels == int(np.argmax(np.bincount(labels[labels >= 0])))


def plane_cloud(points: np.ndarray, request: PlaceRequest, config: PlaceConfig, seed: int,
                base_xy: tuple[float, float] = (0.0, 0.0)) -> PlaneCloud:
    """Find the support surface for a place request in a link_base cloud.

    Args:
        points: (N, 3) cloud in link_base, metres.
        request: table height and tolerance (both 0: FRIDA's 0.1–1.5 m window).
        config: voxel, RANSAC and obstacle settings.
        seed: RANSAC seed.
        base_xy: the arm base in the cloud's frame; points beyond ``config.max_range`` are ignored.

    Returns:
        The surface's voxel centres, its refined plane and height, and the voxel centres of
        everything standing on it up to ``config.obstacle_max_height``.

    Raises:
        BackendError: NO_PLANE when no horizontal surface lies in the window.
    """
    pts = as_points(points)
    lo, hi = height_window(request, config)
    reach = np.hypot(pts[:, 0] - base_xy[0], pts[:, 1] - base_xy[1]) <= config.max_range
    window = np.flatnonzero(reach & (pts[:, 2] >= lo) & (pts[:, 2] <= hi))
    if len(window) < 10:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_PLANE,
                           f"only {len(window)} points between z {lo:.2f} and {hi:.2f} m")
    centres, _ = voxel_grid(np.ascontiguousarray(pts[window]), config.voxel)
    plane = fit_horizontal_plane(centres, distance=config.plane_distance, max_tilt=config.max_tilt,
                                 iterations=config.ransac_iterations, attempts=config.plane_attempts, seed=seed)
    surface = centres[np.abs(heights(centres, plane)) <= config.plane_distance]
    surface = np.ascontiguousarray(surface[_largest_patch(surface, config.voxel)])
    lo_xy, hi_xy = surface[:, :2].min(axis=0), surface[:, :2].max(axis=0)
    h = heights(pts, plane)
    over = (pts[:, 0] >= lo_xy[0]) & (pts[:, 0] <= hi_xy[0]) & (pts[:, 1] >= lo_xy[1]) & (pts[:, 1] <= hi_xy[1])
    standing = over & reach & (h >= config.obstacle_band) & (h <= config.obstacle_max_height)
    obstacles, _ = voxel_grid(np.ascontiguousarray(pts[standing]), config.voxel)
    cx, cy = surface[:, :2].mean(axis=0)
    return PlaneCloud(points=surface, plane=plane, height=float(plane_z(plane, cx, cy)), obstacles=obstacles)
