"""A bar 30 mm high lying on the table is picked from above (the top config's low grip)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.sim.conftest import pick_alone

pytestmark = pytest.mark.sim


@pytest.mark.slow
def test_a_low_bar_is_picked_from_above(tmp_path: Path) -> None:
    # random_urdfs/033, 30 mm high, 30 mm wide, 94 mm long: every top hand died on the tips' sweep,
    # the table clearance after re-centring, or a side patch shorter than min_patch (NO_GRASP, valid 0
    # of 309 placed); the frontal config is not tried below 6 cm.
    pick_alone(tmp_path, "033", "bar")
