"""The naive peer of the grasp bench: one top-down grasp at the centroid, across the narrow axis.

What a hand-written pick often does: take the cluster's xy centroid, close
the fingers along the minor principal axis of its footprint, and come
straight down so that the pads hold the top of the object (but stay clear of
the table).  No collision, antipodal or reachability check.  It implements
the ``Grasping`` protocol so that the bench runs it exactly like the generator.
"""

from __future__ import annotations

import numpy as np

from frida_bt.backends.grasping.frames import signed_height
from frida_bt.backends.grasping.hand import SIM_HAND, HandGeometry
from frida_bt.backends.jobs import ComputeJob
from frida_bt.errors import BackendError
from frida_bt.types import Cluster, Code, FailureKind, Grasp, Pose

TOP_BITE = 0.015
"""The pads hold the top this much of the object, metres."""


class CentroidTopGrasping:
    """Top-down at the centroid, fingers across the narrow axis (the bench's baseline)."""

    def __init__(self, hand: HandGeometry = SIM_HAND) -> None:
        """Keep the hand geometry (its tips decide the lowest safe height)."""
        self._hand = hand

    def grasps(self, cluster: Cluster, config: str, max_candidates: int) -> ComputeJob[tuple[Grasp, ...]]:
        """Return a job with the one baseline grasp (``config`` is ignored)."""
        return ComputeJob("baseline grasp", lambda: (self.grasp(cluster),))

    def grasp(self, cluster: Cluster) -> Grasp:
        """Compute the grasp.

        Raises:
            BackendError: PERCEPTION/NO_GRASP for a cluster with fewer than 3 points.
        """
        pts = np.asarray(cluster.points, dtype=np.float64)
        if len(pts) < 3:
            raise BackendError(FailureKind.PERCEPTION, Code.NO_GRASP, f"cluster '{cluster.label}' is empty")
        xy = pts[:, :2] - pts[:, :2].mean(axis=0)
        _, vecs = np.linalg.eigh(xy.T @ xy)
        narrow = np.array([vecs[0, 0], vecs[1, 0], 0.0])
        height = signed_height(pts, cluster.plane)
        top = float(height.max())
        width = float(np.ptp(xy @ narrow[:2]))
        lowest = self._hand.tip_z(width) + 0.005  # the closed tips stay 5 mm above the table
        z = max(top - TOP_BITE, float(lowest))
        approach = np.array([0.0, 0.0, -1.0])
        x_axis = np.cross(narrow, approach)
        m = np.eye(4)
        m[:3, :3] = np.stack([x_axis, narrow, approach], axis=1)
        centre = pts.mean(axis=0)
        m[:3, 3] = (centre[0], centre[1], float(pts[:, 2].min()) + z - float(height.min()))
        return Grasp(pose=Pose.from_matrix(m), width=width, score=1.0, approach=(0.0, 0.0, -1.0), config="baseline")
