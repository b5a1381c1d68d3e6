"""Pick perception: the object cluster at a detected point, its table and its neighbours.

FRIDA's ClusterObjectFromPoint + RemovePlane + AddPickPrimitives in one pass:
crop ±0.5 m xy / ±0.3 m z around the point *first* (everything after is paid
per point): fit the near-horizontal table plane by seeded RANSAC on a coarse
voxel grid of a strided sample of the crop, then, in one blocked pass over
the cloud, crop every point and split it into table and standing points by
its height over the refined plane; DBSCAN the standing points on a fine
voxel grid, and pick the cluster that contains or is nearest to the point.  Voxel labels map back to every cropped point, so
the object comes back at full resolution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frida_bt.backends.perception.cloud import (
    Plane,
    as_points,
    crop_indices,
    dbscan,
    fit_horizontal_plane,
    heights,
    split_in_box,
    voxel_grid,
)
from frida_bt.backends.perception.config import PickConfig
from frida_bt.backends.perception.primitives import object_primitives, table_box
from frida_bt.errors import BackendError
from frida_bt.types import Cluster, Code, CollisionObject, FailureKind


@dataclass(frozen=True, eq=False)
class Segmentation:
    """Pick perception's full answer, with indices into the input cloud.

    ``object_idx``, ``table_idx`` and ``others_idx`` index the input ``points``;
    ``other_labels`` gives each of ``others_idx`` its neighbour number (0, 1, ...).
    """

    plane: Plane
    object_idx: np.ndarray
    table_idx: np.ndarray
    others_idx: np.ndarray
    other_labels: np.ndarray
    scene_points: np.ndarray


def _clusters(standing: np.ndarray, config: PickConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Voxel and DBSCAN the standing points: (centres, voxel labels, each point's voxel); -1 is noise."""
    centres, inverse = voxel_grid(standing, config.voxel)
    labels = dbscan(centres, config.cluster_eps, config.cluster_min_points)
    if len(labels) and labels.max() >= 0:
        counts = np.bincount(labels[labels >= 0])
        small = np.flatnonzero(counts < config.min_cluster_voxels)
        labels[np.isin(labels, small)] = -1
    return centres, labels, inverse


def _nearest_cluster(centres: np.ndarray, labels: np.ndarray, point: np.ndarray, limit: float) -> int:
    """The cluster whose bounding box is nearest to ``point`` (0 when inside it), ties by nearest voxel.

    A box, not the nearest voxel: a detection point is the median of the visible
    surface, which for a hollow object (a bowl seen from above) floats over its
    empty middle, farther from every wall voxel than the limit.
    """
    valid = labels >= 0
    if not valid.any():
        raise BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER, "nothing stands on the table near the point")
    ids = np.unique(labels[valid])
    dist = np.array([_box_distance(centres[labels == i], point) for i in ids])
    # Boxes of neighbours 2 cm apart can overlap around the point: among boxes within a
    # millimetre of the best, the cluster with the nearest voxel wins.
    tied = np.flatnonzero(dist <= dist.min() + 0.001)
    nearest = [float(np.min(np.linalg.norm(centres[labels == ids[i]] - point, axis=1))) for i in tied]
    best = int(tied[int(np.argmin(nearest))])
    if dist[best] > limit:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER,
                           f"nearest cluster is {dist[best] * 100:.1f} cm from the point "
                           f"(limit {limit * 100:.1f} cm)")
    return int(ids[best])


def _absorb_fragments(centres: np.ndarray, labels: np.ndarray, chosen: int, plane: Plane,
                      config: PickConfig) -> None:
    """Relabel, in place, the clusters that are parts of the chosen one as the chosen one.

    A part has fewer voxels than the object and no voxel above its top, and either
    does not stand on the table (a free-standing object's foot is seen) and lies
    within ``fragment_gap`` of it, or comes so close that the two padded collision
    boxes would overlap (voxel centres within two paddings and a voxel: a strip of a
    flat object's side, split off its top, whose box blocked every lift of the
    attached object).  A neighbour seen only above an occluder is taller than the
    occluder's top, so it is kept apart; one standing beside the object is farther
    than that (clutter leaves 2 cm and more).
    """
    if config.fragment_gap <= 0.0:
        return
    h = heights(centres, plane)
    body = labels == chosen
    top, size = float(h[body].max()), int(body.sum())
    touching = 2.0 * config.primitive_padding + config.voxel
    for other in np.unique(labels[(labels >= 0) & ~body]):
        part = labels == other
        if h[part].max() > top + config.voxel or part.sum() >= size:
            continue
        gap = np.min(np.linalg.norm(centres[part][:, None, :] - centres[body][None, :, :], axis=2))
        standing = h[part].min() < config.fragment_min_height
        if gap <= (touching if standing else config.fragment_gap):
            labels[part] = chosen


def _box_distance(points: np.ndarray, point: np.ndarray) -> float:
    """Distance from ``point`` to the axis-aligned box of ``points``, metres (0 inside)."""
    gap = np.maximum(0.0, np.maximum(points.min(axis=0) - point, point - points.max(axis=0)))
    return float(np.linalg.norm(gap))


def segment(points: np.ndarray, point: tuple[float, float, float], config: PickConfig, seed: int) -> Segmentation:
    """Segment the object at ``point`` out of a link_base cloud.

    Args:
        points: (N, 3) cloud in link_base, metres; float64 contiguous is fastest.
        point: the detected point on the object, link_base, metres.
        config: crop, voxel, plane and cluster settings.
        seed: RANSAC seed; the same seed and cloud give the same answer.

    Raises:
        BackendError: NO_CLUSTER when nothing is near the point, NO_PLANE when no table is found.
    """
    pts = as_points(points)
    p = np.asarray(point, dtype=np.float64)
    half = np.array([config.crop_xy, config.crop_xy, config.crop_z])
    lo, hi = p - half, p + half
    # The plane needs few points: crop a fixed-stride sample (deterministic, even in image
    # order) of about 2 x max_points rows; about half of a table-top view survives the crop.
    sample_rows = pts[:: max(1, math.ceil(len(pts) / (2 * config.max_points)))]
    sample = np.ascontiguousarray(sample_rows[crop_indices(sample_rows, lo, hi)])
    if len(sample) < 10:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER, f"only {len(sample)} points around the point")
    coarse, _ = voxel_grid(sample, config.plane_voxel)
    plane = fit_horizontal_plane(coarse, distance=config.plane_distance, max_tilt=config.max_tilt,
                                 iterations=config.ransac_iterations, attempts=config.plane_attempts,
                                 seed=seed, max_z=p[2] + 0.02)
    # Every cropped point, at full resolution, is classified against the plane.
    table_idx, standing_idx = split_in_box(pts, lo, hi, plane, config.table_band)
    centres, voxel_labels, inverse = _clusters(np.ascontiguousarray(pts[standing_idx]), config)
    chosen = _nearest_cluster(centres, voxel_labels, p, config.max_point_distance)
    _absorb_fragments(centres, voxel_labels, chosen, plane, config)
    point_labels = voxel_labels[inverse] if len(voxel_labels) else np.zeros(0, dtype=np.int64)
    obj = point_labels == chosen
    other = (point_labels >= 0) & ~obj
    _, other_labels = np.unique(point_labels[other], return_inverse=True)
    coarse_table = coarse[np.abs(heights(coarse, plane)) <= config.plane_distance]
    return Segmentation(plane=plane, object_idx=standing_idx[obj], table_idx=table_idx,
                        others_idx=standing_idx[other], other_labels=other_labels.astype(np.int64),
                        scene_points=np.ascontiguousarray(np.vstack([coarse_table, centres[voxel_labels >= 0]])))


def primitives_of(seg: Segmentation, points: np.ndarray, label: str, config: PickConfig) -> tuple[CollisionObject, ...]:
    """Collision objects: the table box 'table', the object as ``label``, neighbours 'other_<i>'."""
    out = [table_box(points[seg.table_idx], seg.plane, config.table_thickness)] if len(seg.table_idx) else []
    out += object_primitives(points[seg.object_idx], seg.plane, label, config.primitive,
                             config.primitive_padding, config.sphere_voxel)
    for i in range(int(seg.other_labels.max()) + 1 if len(seg.other_labels) else 0):
        members = points[seg.others_idx[seg.other_labels == i]]
        out += object_primitives(members, seg.plane, f"other_{i}", config.primitive,
                                 config.primitive_padding, config.sphere_voxel)
    return tuple(out)


def pick_cluster(points: np.ndarray, label: str, point: tuple[float, float, float], config: PickConfig,
                 seed: int) -> Cluster:
    """Run :func:`segment` and package the answer as a :class:`Cluster` with collision primitives."""
    pts = as_points(points)
    seg = segment(pts, point, config, seed)
    return Cluster(label=label, points=np.ascontiguousarray(pts[seg.object_idx]), plane=seg.plane,
                   others=np.ascontiguousarray(pts[seg.others_idx]), primitives=primitives_of(seg, pts, label, config),
                   scene_points=seg.scene_points)
