"""Fixtures of the grasping tests: seeded synthetic clusters and a generator."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.grasping.synthetic import make_cluster
from frida_bt.types import Cluster


@pytest.fixture
def box_cluster() -> Cluster:
    """A 5 x 9 x 12 cm box at yaw 0.3 rad, seen from all sides (no viewpoint), 1 mm noise."""
    return make_cluster("box", (0.05, 0.09, 0.12), (0.02, -0.45), np.random.default_rng(3), yaw=0.3,
                        viewpoint=None, label="box")


@pytest.fixture
def can_cluster() -> Cluster:
    """A 6.6 x 12 cm can seen from above the arm base (a single view), 1 mm noise."""
    return make_cluster("cylinder", (0.033, 0.12), (0.0, -0.45), np.random.default_rng(4), label="can")
