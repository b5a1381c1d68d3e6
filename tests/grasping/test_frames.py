"""Voxels and Darboux frames on known surfaces."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.grasping import frames
from frida_bt.backends.grasping.synthetic import cylinder_surface


def test_voxelise_is_independent_of_point_order() -> None:
    pts = np.random.default_rng(0).uniform(0, 0.1, size=(2000, 3))
    a = frames.voxelise(pts, 0.01)
    b = frames.voxelise(pts[::-1].copy(), 0.01)
    np.testing.assert_allclose(a, b)
    assert len(a) <= 1000


@pytest.mark.parametrize("scale", [0.3, 1e12])  # a table's cloud, and rows too spread out for one int64 key
def test_voxelise_gives_the_cells_of_a_row_wise_unique_in_its_order(scale: float) -> None:
    pts = np.random.default_rng(2).normal(0.0, scale, size=(20000, 3))
    pts = np.concatenate([pts, pts[:5000] + 1e-4 * scale])  # cells of several points
    keys = np.floor(pts / 0.003).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse.reshape(-1), pts)
    assert np.array_equal(frames.voxelise(pts, 0.003), sums / counts[:, None])  # bit for bit


@pytest.mark.sim
def test_darboux_frame_of_a_cylinder_side_has_the_axis_vertical() -> None:
    rng = np.random.default_rng(1)
    pts, _ = cylinder_surface(0.04, 0.2, 6000, rng)
    side = np.flatnonzero((pts[:, 2] > 0.05) & (pts[:, 2] < 0.15))[:50]
    normals = frames.estimate_normals(pts, 0.012)
    surf = frames.darboux_frames(pts, normals, side, 0.015)
    radial = pts[side, :2] / np.linalg.norm(pts[side, :2], axis=1, keepdims=True)
    assert np.all(np.abs(surf.axis[:, 2]) > 0.95)
    assert np.all(np.einsum("ij,ij->i", surf.normal[:, :2], radial) > 0.95)  # outward
    np.testing.assert_allclose(np.cross(surf.normal, surf.binormal), surf.axis, atol=1e-9)
