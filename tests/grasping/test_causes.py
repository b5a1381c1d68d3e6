"""Regression tests of the causes of failed sim holds (one test per cause fixed)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from frida_bt.backends.grasping.gpd import GpdGrasping
from frida_bt.backends.grasping.synthetic import make_cluster
from frida_bt.types import Cluster

pytestmark = pytest.mark.sim  # open3d normals

CENTRE = np.array([0.0, -0.45])


@pytest.fixture(scope="module")
def cup() -> Cluster:
    """An open-top container 7.2 cm across, 5 mm wall (the sim cup), seen from above the arm base."""
    return make_cluster("tube", (0.036, 0.10, 0.005), tuple(CENTRE), np.random.default_rng(5), label="cup")


def _generator(**changes: object) -> GpdGrasping:
    gen = GpdGrasping(rng=np.random.default_rng(0), time_budget_s=30.0)
    if changes:
        gen._configs["top"] = dataclasses.replace(gen.config("top"), **changes)
    return gen


def test_top_down_hands_along_the_axis_close_across_a_containers_body(cup) -> None:
    # Cause: rotations about a side sample's horizontal normal or its vertical axis never
    # point the approach down, and the 5 mm rim alone gives (almost) no top-down hand,
    # so the top config fell back on chords and the handle.
    without = _generator(hand_axes=("curvature", "normal"))
    found = without.search(cup, without.config("top"))
    assert len(found.score) < 20
    gen = _generator()
    assert "axis" in gen.config("top").hand_axes
    grasps = gen.compute(cup, "top", 5)
    assert gen.last_stats["valid"] >= 200
    for g in grasps[:3]:
        m = g.pose.matrix()
        assert m[2, 2] < -0.95  # top-down
        closing = m[:2, 1] / np.linalg.norm(m[:2, 1])
        off = m[:2, 3] - CENTRE
        # The closing line passes the body's axis within 1.5 cm (a 6.5 cm chord or wider).
        assert abs(off[0] * closing[1] - off[1] * closing[0]) < 0.015
        assert g.width >= 0.062


@pytest.mark.parametrize("seed", [0, 3])
def test_one_sided_grasps_rank_behind_two_sided_ones(seed: int) -> None:
    # Cause: a sphere's far side bulges out below the visible horizon, so a hand closing
    # along the view has a short width and sits off centre (apples not lifted in sim).
    # Seen from low in front (-y), those are the grasps closing along y.
    apple = make_cluster("sphere", (0.037,), tuple(CENTRE), np.random.default_rng(seed), label="apple",
                         viewpoint=(0.0, -0.05, 0.35))
    grasps = _generator().compute(apple, "top", 3)
    assert len(grasps) == 3
    for g in grasps:
        assert abs(g.pose.matrix()[1, 1]) < 0.9 and g.width >= 0.06
    # The one-sided grasps are still found; they only rank lower.
    gen = _generator()
    found = gen.search(apple, gen.config("top"))
    assert np.any((np.abs(found.rotation[:, 1, 1]) > 0.9) & (found.width < 0.06))


def _through_axis(found, width: float) -> int:
    closing = found.rotation[:, :2, 1] / np.linalg.norm(found.rotation[:, :2, 1], axis=1, keepdims=True)
    off = found.position[:, :2] - CENTRE
    line = np.abs(off[:, 0] * closing[:, 1] - off[:, 1] * closing[:, 0])
    return int(np.sum((line < 0.006) & (found.width >= width)))


def test_placements_of_most_support_span_a_containers_body(cup, monkeypatch) -> None:
    # Cause: along a radial closing axis every placement from straddling the near wall
    # (one finger in the cup) to spanning the body is collision-free, and GPD's middle
    # valid placement straddles the wall; such hands die on the swept-tip check, so
    # grasps through the cup's axis were missing (1 of 541 valid in a sim cup).
    gen = _generator()
    spanning = _through_axis(gen.search(cup, gen.config("top")), 0.065)
    assert spanning >= 50
    from frida_bt.backends.grasping import candidates

    monkeypatch.setattr(candidates, "_support", lambda zmin, offsets, depth, hand, reach: np.zeros(depth.shape))
    middle = _generator()
    assert _through_axis(middle.search(cup, middle.config("top")), 0.065) < spanning / 3
