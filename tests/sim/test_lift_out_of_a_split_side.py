"""A blob whose far, lower side the view splits off as a neighbour is lifted: that neighbour's padded box
overlaps the held blob's at the grasp, and a straight lift cannot deepen the overlap (motion/planner.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.sim.conftest import pick_alone

pytestmark = pytest.mark.sim


@pytest.mark.slow
def test_a_blob_with_its_far_side_split_off_is_picked_cleanly(tmp_path: Path) -> None:
    # random_urdfs/283 alone on the table, as the object-set bench lays it out (seed 3000): its far side,
    # 43-51 mm up and 30 mm off the rest, is other_0; every lift failed CARTESIAN_INCOMPLETE before
    pick_alone(tmp_path, "283", "blob")
