"""Flat-object (cutlery) and rim (bowl) grasp estimates from one frame's detection box.

FRIDA's flat_grasp_estimator, on link_base points rather than raw depth: a
depth threshold only means "above the table" when the camera looks straight
down, while a height over the fitted table plane means it from any view.
Per frame: deproject the box, fit the table, keep points 1.5–50 mm above it,
take the largest blob, run PCA on its xy, reject a blob that is not
elongated (NOT_ELONGATED), and shift the grasp toward the handle (the
narrower and thicker end).  :func:`average_flat` fuses the per-frame estimates (median
position, sign-aligned mean axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frida_bt.backends.perception.cloud import dbscan, deproject, fit_horizontal_plane, heights, voxel_grid
from frida_bt.backends.perception.config import FlatConfig
from frida_bt.errors import BackendError
from frida_bt.types import Code, Detection, FailureKind, Pose, RGBDFrame

DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class FlatEstimate:
    """One frame's estimate: grasp position (link_base, m), unit xy axis toward the handle, elongation."""

    position: np.ndarray
    axis: np.ndarray
    elongation: float


def _table_and_blob(points: np.ndarray, config: FlatConfig, seed: int, top: float) -> tuple[float, np.ndarray]:
    """Fit the table in the box; return (table z, the largest blob between min and max height)."""
    if len(points) < config.min_points:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER, f"only {len(points)} valid pixels in the box")
    coarse, _ = voxel_grid(points, 0.004)
    plane = fit_horizontal_plane(coarse, distance=config.plane_distance, max_tilt=np.radians(5.0), iterations=200,
                                 attempts=2, seed=seed)
    below = coarse[heights(coarse, plane) < -2 * config.plane_distance]
    if len(below) >= max(config.min_points, 0.05 * len(coarse)):
        # A wide flat object (a plate) can fill the box and win RANSAC: the table is the lower plane.
        plane = fit_horizontal_plane(below, distance=config.plane_distance, max_tilt=np.radians(5.0),
                                     iterations=200, attempts=2, seed=seed + 1)
    h = heights(points, plane)
    obj = points[(h >= config.min_height) & (h <= top)]
    if len(obj) < config.min_points:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER,
                           f"{len(obj)} points stand {config.min_height * 1000:.1f}-{top * 1000:.0f} mm "
                           "above the table in the box")
    centres, inverse = voxel_grid(obj, 0.003)
    labels = dbscan(centres, config.blob_eps, 3)[inverse]
    if labels.max() < 0:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER, "no connected blob above the table")
    blob = obj[labels == int(np.argmax(np.bincount(labels[labels >= 0])))]
    cz = float(np.median(points[np.abs(h) <= config.plane_distance, 2]))
    return cz, blob


def _slenderness(blob: np.ndarray, rel: np.ndarray, s: np.ndarray, axis: np.ndarray, table_z: float,
                 half: np.ndarray) -> float:
    """Width over thickness of one half of the blob: the handle is the narrow, thick end.

    FRIDA uses width alone; a knife's blade is barely wider than its handle, but much thinner.
    """
    t = rel[half] @ np.array([-axis[1], axis[0]])
    width = np.percentile(t, 90) - np.percentile(t, 10)
    thickness = np.percentile(blob[half, 2], 90) - table_z
    return float(width / max(thickness, 1e-3))


def _roi_points(frame: RGBDFrame, detection: Detection, config: FlatConfig) -> np.ndarray:
    """link_base points of the detection box, grown by a quarter of its size so the table shows around it."""
    u0, v0, u1, v1 = detection.bbox
    m = max(config.roi_margin, int(0.25 * max(u1 - u0, v1 - v0)))
    return deproject(frame.depth, frame.intrinsics, frame.camera_pose, (u0 - m, v0 - m, u1 + m, v1 + m),
                     config.max_depth)


def estimate_flat(frame: RGBDFrame, detection: Detection, config: FlatConfig, seed: int) -> FlatEstimate:
    """Estimate a top-down handle grasp of a flat object from one frame.

    Raises:
        BackendError: NO_CLUSTER when the box holds no object, NOT_ELONGATED when the blob's
            principal standard deviations are closer than ``config.min_elongation``.
    """
    pts = _roi_points(frame, detection, config)
    table_z, blob = _table_and_blob(pts, config, seed, config.max_height)
    xy = blob[:, :2]
    centre = xy.mean(axis=0)
    evals, evecs = np.linalg.eigh(np.cov((xy - centre).T))
    elongation = float(np.sqrt(max(evals[1], 1e-12) / max(evals[0], 1e-12)))
    if elongation < config.min_elongation:
        raise BackendError(FailureKind.PERCEPTION, Code.NOT_ELONGATED,
                           f"'{detection.label}' is not elongated: principal spread ratio {elongation:.2f} "
                           f"< {config.min_elongation:.2f}; use a rim or GPD grasp")
    axis = evecs[:, 1]
    s = (xy - centre) @ axis
    if _slenderness(blob, xy - centre, s, axis, table_z, s >= np.median(s)) < _slenderness(
            blob, xy - centre, s, axis, table_z, s < np.median(s)):
        axis, s = -axis, -s  # point the axis at the handle end
    half = float(np.percentile(np.abs(s), 90))
    target = centre - axis * config.handle_shift * half
    return FlatEstimate(np.array([target[0], target[1], table_z + config.grasp_height]), axis, elongation)


def flat_pose(position: np.ndarray, axis: np.ndarray) -> Pose:
    """gripper_grasp_frame pose: z down (approach), x along the handle, y across it (closing axis)."""
    x = np.array([axis[0], axis[1], 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(DOWN, x)
    m = np.eye(4)
    m[:3, :3] = np.column_stack([x, y, DOWN])
    m[:3, 3] = position
    return Pose.from_matrix(m)


def average_flat(estimates: list[FlatEstimate]) -> Pose:
    """Fuse per-frame estimates: median position, mean of the sign-aligned axes."""
    position = np.median(np.array([e.position for e in estimates]), axis=0)
    ref = estimates[0].axis
    axis = np.sum([e.axis if e.axis @ ref >= 0 else -e.axis for e in estimates], axis=0)
    return flat_pose(position, axis / np.linalg.norm(axis))


def estimate_rim(frame: RGBDFrame, detection: Detection, config: FlatConfig, seed: int) -> np.ndarray:
    """One frame's rim grasp point of a bowl: the near rim, as FRIDA's estimator picks it.

    Keeps the top ring (within ``rim_band`` of the 90th-percentile height); the rim point
    is the median xy of the ring points nearest the robot at the ring's 90th-percentile
    height.  Returns a (2, 3) array [rim point, ring centre] in link_base.
    """
    pts = _roi_points(frame, detection, config)
    _, blob = _table_and_blob(pts, config, seed, 0.4)
    z90 = np.percentile(blob[:, 2], 90)
    ring = blob[blob[:, 2] >= z90 - config.rim_band]
    d = np.hypot(ring[:, 0] - config.base_xy[0], ring[:, 1] - config.base_xy[1])
    k = max(10, int(round(config.rim_nearest_fraction * len(ring))))
    rim = np.median(ring[np.argsort(d)[:k]], axis=0)
    rim[2] = z90  # the near ring points lie on the outer wall, below the rim's top
    return np.array([rim, ring.mean(axis=0)])


def rim_pose(rim: np.ndarray, centre: np.ndarray) -> Pose:
    """gripper_grasp_frame on the rim: z down, y radial (the fingers pinch the wall)."""
    radial = np.array([rim[0] - centre[0], rim[1] - centre[1], 0.0])
    y = radial / max(np.linalg.norm(radial), 1e-9)
    x = np.cross(y, DOWN)
    m = np.eye(4)
    m[:3, :3] = np.column_stack([x, y, DOWN])
    m[:3, 3] = rim
    return Pose.from_matrix(m)
