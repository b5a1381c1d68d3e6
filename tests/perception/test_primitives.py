"""Collision primitives' geometry: the 2-D hull under the fitted boxes."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.perception import primitives


def _chain(xy: np.ndarray) -> np.ndarray:
    """The monotone chain over every point, without the octagon's shortcut (the oracle)."""
    pts = np.unique(xy, axis=0)
    out: list[np.ndarray] = []
    for seq in (pts, pts[::-1]):
        half: list[np.ndarray] = []
        for p in seq:
            while len(half) >= 2 and primitives._cross(half[-1] - half[-2], p - half[-2]) <= 0:
                half.pop()
            half.append(p)
        out += half[:-1]
    return np.array(out)


@pytest.mark.parametrize("seed", range(6))
def test_the_hull_is_the_full_chains_vertex_for_vertex(seed: int) -> None:
    rng = np.random.default_rng(seed)
    shapes = [rng.uniform(-0.05, 0.05, (3000, 2)),  # a box seen from above
              rng.normal(0.0, 0.02, (2000, 2)),  # a blob
              np.round(rng.uniform(-0.03, 0.03, (1500, 2)), 3),  # a grid with collinear runs and repeats
              rng.uniform(-0.05, 0.05, (5, 2)),
              np.array([[0.0, 0.0], [0.01, 0.0], [0.02, 0.0], [0.0, 0.01]])]  # collinear points on an edge
    for xy in shapes:
        assert np.array_equal(primitives._hull(xy), _chain(xy))


def test_points_inside_the_octagon_of_extremes_are_dropped_and_its_corners_kept() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5], [0.5, 0.0]])
    assert primitives._outside_octagon(square).tolist() == [True, True, True, True, False, True]
