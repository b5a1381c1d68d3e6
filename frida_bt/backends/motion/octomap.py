"""An octomap-like occupancy map built from camera clouds (MoveIt's octomap, without ROS).

``update_octomap`` inserts the camera cloud; ``clear_octomap`` empties it.
Occupied voxels become one coal ``OcTree`` in the exact collision model and a
small "steps to the nearest occupied voxel" grid for the sphere broad phase.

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

from frida_bt.backends.motion import spheres as sph


class OccupancyMap:
    """A set of occupied voxels in link_base.

    Args:
        resolution: voxel edge, metres.
        bounds: (lo, hi) corners of the mapped workspace; points outside are ignored, metres.
        max_query_radius: largest sphere radius the broad phase will ask about, metres.
    """

    def __init__(self, resolution: float = 0.02,
                 bounds: tuple[Sequence[float], Sequence[float]] = ((-1.2, -1.2, -0.05), (1.2, 1.2, 1.6)),
                 max_query_radius: float = 0.2) -> None:
        self.resolution = float(resolution)
        self._lo = np.asarray(bounds[0], dtype=float)
        self._hi = np.asarray(bounds[1], dtype=float)
        self._steps = int(np.ceil(max_query_radius / self.resolution)) + 2
        self._keys = np.zeros((0, 3), dtype=np.int64)
        self._field: np.ndarray | None = None
        self._origin = np.zeros(3, dtype=np.int64)
        self.version = 0

    # ------------------------------------------------------------------ contents

    def __len__(self) -> int:
        return len(self._keys)

    def clear(self) -> None:
        """Forget every voxel."""
        self._keys = np.zeros((0, 3), dtype=np.int64)
        self._field = None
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
            inside = sph.box_distance(pts, inv_pose, np.asarray(half) + self.resolution) <= 0.0
            pts = pts[~inside]
        keys = np.floor(pts / self.resolution).astype(np.int64)
        self._keys = np.unique(np.concatenate([self._keys, keys]), axis=0)
        self._field = None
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

    # ------------------------------------------------------------------ broad phase

    def maybe_hits(self, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """Return True where a sphere may touch an occupied voxel (never False when it does).

        Args:
            centres: (..., 3) sphere centres in link_base, metres.
            radii: (...) or broadcastable radii, metres.

        Returns:
            Boolean array of the centres' leading shape.
        """
        if not len(self._keys):
            return np.zeros(centres.shape[:-1], dtype=bool)
        field = self._distance_field()
        cell = np.floor(centres / self.resolution).astype(np.int64) - self._origin
        inside = np.all((cell >= 0) & (cell < np.array(field.shape)), axis=-1)
        steps = np.full(centres.shape[:-1], 255, dtype=np.int64)
        idx = cell[inside]
        steps[inside] = field[idx[..., 0], idx[..., 1], idx[..., 2]]
        # L-inf steps between cells bound the Euclidean gap from below, so this never misses:
        # gap(sphere centre, voxel) >= (steps - 1) * res, minus nothing more.
        return (steps - 1) * self.resolution < radii

    def _distance_field(self) -> np.ndarray:
        """Chessboard distance (in cells, capped) from every cell to the nearest occupied voxel."""
        if self._field is not None:
            return self._field
        pad = self._steps
        self._origin = self._keys.min(axis=0) - pad
        shape = tuple(self._keys.max(axis=0) - self._origin + pad + 1)
        occupied = np.zeros(shape, dtype=bool)
        k = self._keys - self._origin
        occupied[k[:, 0], k[:, 1], k[:, 2]] = True
        field = np.full(shape, 255, dtype=np.uint8)
        field[occupied] = 0
        grown = occupied
        for step in range(1, pad + 1):
            grown = _dilate(grown)
            field[grown & (field == 255)] = step
        self._field = field
        return field


def _dilate(mask: np.ndarray) -> np.ndarray:
    """Grow a 3-D boolean mask by one cell in the 26-neighbourhood (separable max filter)."""
    out = mask.copy()
    for axis in range(3):
        grown = out.copy()
        lead = [slice(None)] * 3
        trail = [slice(None)] * 3
        lead[axis], trail[axis] = slice(1, None), slice(None, -1)
        grown[tuple(lead)] |= out[tuple(trail)]
        grown[tuple(trail)] |= out[tuple(lead)]
        out = grown
    return out
