"""Top-down grasps of low bodies (about 30 mm high) lying on the table.

The hand search stops the hand where the closed tips clear the table: the open
tips then end about 16 mm above it, so the open pads see only the top half of
a 30 mm body's sides, and the tips' sweep meets the sides' lower half.  The
low grip (``low_grip_gap``) re-checks such hands gripping where the pads end
up closed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from frida_bt.backends.grasping import filters
from frida_bt.backends.grasping.gpd import GpdGrasping
from frida_bt.backends.grasping.hand import SIM_HAND
from frida_bt.backends.grasping.synthetic import make_cluster

pytestmark = pytest.mark.sim  # open3d normals

CENTRE = (0.02, -0.45)
YAW = 0.3
BAR = (0.030, 0.094, 0.030)
"""A bar 30 mm wide and high, 94 mm long (random_urdfs/033's extents), lying on the table."""


def _bar(seed: int):
    return make_cluster("box", BAR, CENTRE, np.random.default_rng(seed), yaw=YAW, label="bar")


def _generator(**changes: object) -> GpdGrasping:
    gen = GpdGrasping(rng=np.random.default_rng(0), time_budget_s=30.0)
    gen._configs["top"] = dataclasses.replace(gen.config("top"), **changes)
    return gen


@pytest.mark.parametrize("seed", [1, 2])
def test_a_low_bar_has_many_more_top_grasps_with_the_low_grip(seed: int) -> None:
    # Before the low grip (and at main, where a short seen patch was never an edge pair): 0 valid.
    bar = _bar(seed)
    without = _generator(low_grip_gap=0.0)
    few = len(without.search(bar, without.config("top")).score)
    assert few < 15
    gen = _generator()
    assert len(gen.search(bar, gen.config("top")).score) >= max(50, 4 * few)
    grasps = gen.compute(bar, "top", 5)
    assert len(grasps) >= 3
    across = np.array([np.cos(YAW), np.sin(YAW), 0.0])  # the bar's 30 mm axis
    clearance = gen.config("top").table_clearance
    square = []
    for g in grasps:
        m = g.pose.matrix()
        assert m[2, 2] < -0.85  # from above
        assert g.width <= gen.config("top").max_aperture
        # The closed tips clear the table and reach the bar's lower half.
        tip = m[:3, 3] + m[:3, 2] * float(SIM_HAND.tip_z(g.width))
        assert clearance - 1e-6 <= tip[2] <= BAR[2] / 2.0
        cos = abs(m[:3, 1] @ across)
        # Across the bar: about its width along the closing axis, over the finger's 34 mm across it.
        tan = np.sqrt(1.0 - cos**2) / cos
        square.append(cos > 0.9 and BAR[0] - 0.004 <= g.width <= BAR[0] / cos + 2 * SIM_HAND.finger_half_x * tan
                      + 0.004 and abs((m[:2, 3] - np.asarray(CENTRE)) @ across[:2]) < 0.006)
    # The best closes square across the bar, over it; so do most of the rest (a few close diagonally).
    assert square[0] and sum(square) >= 3, square


def test_the_low_grip_leaves_a_tall_box_alone() -> None:
    # A 12 cm box standing on the table: no hand's closed tips end near the table, so the low grip
    # changes nothing (same valid grasps, same order).
    box = make_cluster("box", (0.05, 0.09, 0.12), CENTRE, np.random.default_rng(2), yaw=YAW, label="box")
    with_low = _generator().search(box, _generator().config("top"))
    without = _generator(low_grip_gap=0.0)
    found = without.search(box, without.config("top"))
    assert len(found.score) >= 20
    np.testing.assert_array_equal(with_low.position, found.position)
    np.testing.assert_array_equal(with_low.score, found.score)


def test_the_closed_window_reaches_down_to_the_closed_tips() -> None:
    # One hand, points on both sides of a 30 mm body from the knuckle stop down to 2 mm short of
    # where the tips end up closed on it; one object point 20 mm further, out of every window.
    z = np.linspace(SIM_HAND.palm_z + 0.001, float(SIM_HAND.tip_z(0.030)) - 0.002, 12)
    pts = np.concatenate([np.stack([np.zeros_like(z), np.full_like(z, s * 0.015), z], axis=1) for s in (-1, 1)])
    pts = np.concatenate([pts, [[0.0, 0.0, 0.045]]])
    x, y, zz = (pts[:, k][None, :] for k in range(3))
    is_object = np.ones(len(pts), dtype=bool)
    open_region, _ = filters._closing(x, y, zz, is_object, SIM_HAND, closed_window=False)
    closed_region, foreign = filters._closing(x, y, zz, is_object, SIM_HAND, closed_window=True)
    assert open_region.sum() == 2 * int(np.sum(z <= SIM_HAND.tip_open))
    assert closed_region.sum() == 2 * len(z)  # all but the far point
    assert not foreign.any()
