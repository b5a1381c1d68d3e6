"""The place oracle: clearance to the other objects from ground-truth geometry, and ``placed_ok``."""

from __future__ import annotations

import pytest

from frida_bt.backends.sim.oracles import PLACE_CLEARANCE
from frida_bt.backends.sim.world import SimConfig, SimWorld

pytestmark = pytest.mark.sim

CAN_RADIUS = 0.033


def two_cans(gap: float) -> SimWorld:
    """A target can and another can whose surfaces are ``gap`` metres apart (centres along x)."""
    spec = {"name": "two_cans", "target": "can", "clutter": "high",
            "objects": [{"kind": "can", "x": 0.0, "y": -0.45, "yaw": 0.0},
                        {"kind": "can", "x": 2 * CAN_RADIUS + gap, "y": -0.45, "yaw": 0.0}]}
    return SimWorld(SimConfig(scene=spec, seed=0, camera_width=32, camera_height=24))


@pytest.mark.parametrize("gap", [0.020, 0.050])
def test_clearance_is_the_gap_between_the_objects_surfaces(gap: float) -> None:
    with two_cans(gap) as world:
        world.step(0.2)
        world.monitor.carried.add("can")  # as if the arm had carried it there
        verdict = world.oracle("can")
        assert verdict["placed_upright"] and verdict["placed_on"] == "table"
        assert verdict["place_clearance"] == pytest.approx(gap, abs=0.002)
        assert verdict["placed_clear"] is (gap >= PLACE_CLEARANCE)
        assert verdict["placed_ok"] is (gap >= PLACE_CLEARANCE)


def test_an_object_alone_is_clear_and_a_touched_one_is_not_placed() -> None:
    spec = {"name": "one_can", "target": "can", "objects": [{"kind": "can", "x": 0.0, "y": -0.45}]}
    with SimWorld(SimConfig(scene=spec, seed=0, camera_width=32, camera_height=24)) as world:
        untouched = world.oracle("can")
        assert untouched["rests_on"] == "table" and untouched["placed_ok"] is None  # nothing was placed
        world.monitor.carried.add("can")  # as if the arm had carried it there
        verdict = world.oracle("can")
        assert verdict["place_clearance"] is None and verdict["placed_clear"] and verdict["placed_ok"]
        assert not world.oracle("can", status="CANCELED")["placed_ok"]
        world.monitor.contacts.add(("link6", "can"))  # as if the arm had hit it on the way
        assert not world.oracle("can")["placed_ok"]
