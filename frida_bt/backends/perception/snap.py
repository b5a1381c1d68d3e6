"""Snap a point onto the support plane (FRIDA's fix_position_to_plane).

The height comes from the surface points around the point's xy (a median,
robust to a few stray points), and from the fitted plane where the cloud has
no points nearby (occluded or outside the view).
"""

from __future__ import annotations

import numpy as np

from frida_bt.backends.perception.cloud import plane_z
from frida_bt.types import PlaneCloud, Point

SNAP_RADIUS = 0.03
"""Surface points within this xy distance set the height, metres."""
MIN_SUPPORT = 5
"""Fewer surface points than this around the point: use the plane equation."""


def snap_to_plane(point: Point, plane: PlaneCloud, radius: float = SNAP_RADIUS) -> Point:
    """Return ``point`` with z on the surface under it; x, y and frame unchanged."""
    x, y, _ = point.xyz
    pts = plane.points
    z = float(plane_z(plane.plane, x, y))
    if pts is not None and len(pts):
        near = np.hypot(pts[:, 0] - x, pts[:, 1] - y) <= radius
        if int(near.sum()) >= MIN_SUPPORT:
            z = float(np.median(pts[near, 2]))
    return Point((float(x), float(y), z), point.frame)
