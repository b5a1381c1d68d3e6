"""An octomap-like occupancy map built from camera clouds (MoveIt's octomap, without ROS).

``update_octomap`` inserts the camera cloud; ``clear_octomap`` empties it.
Occupied voxels become one coal ``OcTree`` in the collision model.

Resolution: 2 cm by default.  FRIDA ran 2.5 cm and once tried 5 cm with
padding, which made each small object sit inside its own voxels and cost
8-14 s per pick ("unable to sample any valid states for goal tree").  Two
measures keep the target out of its own way here: voxels inside known scene
objects (the cluster primitives, the table), grown by one voxel, are carved
out on insertion, so the target is represented only by its primitive, which
``allowed_contacts`` can switch off; and the map has no extra padding.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class OccupancyMap:
    """A set of occupied voxels in link_base.

    Args:
        resolution: voxel edge, metres.
        bounds: (lo, hi) corners of the mapped workspace; points outside are ignored, metres.
    """

    def __init__(self, resolution: float = 0.02,
                 bounds: tuple[Sequence[float], Sequence[float]] = ((-1.2, -1.2, -0.05), (1.2, 1.2, 1.6))) -> None:
        self.resolution = float(resolution)
        self._lo = np.asarray(bounds[0], dtype=float)
        self._hi = np.asarray(bounds[1], dtype=float)
        self._keys = np.zeros((0, 3), dtype=np.int64)
        self.version = 0

    # ------------------------------------------------------------------ contents

    def __len__(self) -> int:
        return len(self._keys)

    def clear(self) -> None:
        """Forget every voxel."""
        self._keys = np.zeros((0, 3), dtype=np.int64)
        self.version += 1

    def insert(self, points: np.ndarray, carve: Sequence[tuple[np.ndarray, np.ndarray]] = ()) -> int:
        """Mark the voxels of ``points`` occupied, except inside the ``carve`` boxes.

        Args:
            points: (N, 3) cloud in link_base, metres (the robot already removed).
            carve: (inv_pose 4x4 box <- link_base, half sizes (3,)) of known objects;
                points inside them (grown by one voxel) are not inserted.

        Returns:
            How many voxels the map holds afterwards.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        pts = pts[np.all((pts >= self._lo) & (pts <= self._hi), axis=1)]
        for inv_pose, half in carve:
            inside = _box_distance(pts, inv_pose, np.asarray(half) + self.resolution) <= 0.0
            pts = pts[~inside]
        keys = np.floor(pts / self.resolution).astype(np.int64)
        self._keys = np.unique(np.concatenate([self._keys, keys]), axis=0)
        self.version += 1
        return len(self._keys)

    def centres(self) -> np.ndarray:
        """Return the occupied voxel centres, (M, 3) metres."""
        return (self._keys + 0.5) * self.resolution

    def coal_geometry(self):  # -> coal.OcTree | None
        """Return the map as a coal OcTree (None when empty)."""
        if not len(self._keys):
            return None
        import coal

        return coal.makeOctree(self.centres(), self.resolution)


def _box_distance(centres: np.ndarray, inv_pose: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Distance from points (..., 3) in link_base to a solid box (0 inside); ``inv_pose``: box <- link_base."""
    local = centres @ inv_pose[:3, :3].T + inv_pose[:3, 3]
    excess = np.maximum(np.abs(local) - half, 0.0)
    return np.sqrt((excess**2).sum(-1))
