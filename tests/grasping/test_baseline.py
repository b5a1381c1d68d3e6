"""The bench's naive peer: top-down at the centroid across the narrow axis."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.grasping.baseline import TOP_BITE, CentroidTopGrasping


def test_baseline_closes_across_the_narrow_axis(box_cluster) -> None:
    grasp = CentroidTopGrasping().grasp(box_cluster)
    m = grasp.pose.matrix()
    narrow = np.array([np.cos(0.3), np.sin(0.3), 0.0])
    assert abs(m[:3, 1] @ narrow) > 0.99
    np.testing.assert_allclose(m[:3, 2], [0.0, 0.0, -1.0], atol=1e-9)
    assert grasp.width == pytest.approx(0.05, abs=0.008)  # extent of the noisy points
    assert m[2, 3] == pytest.approx(0.12 - TOP_BITE, abs=0.004)
