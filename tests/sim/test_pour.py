"""Pour particles judged by the oracle: a scripted tilt over the bowl fills it, one over the table spills."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.sim.scenes import load_spec
from frida_bt.backends.sim.world import SimConfig, SimWorld

pytestmark = pytest.mark.sim


def pour(scripted, offset_x: float, count: int) -> dict:
    """Pick the cup of the 'pour' scene, carry it ``offset_x`` m beside the bowl centre, tilt, wait."""
    spec = load_spec("pour")
    spec["particles"] = {**spec["particles"], "count": count}
    with SimWorld(SimConfig(scene=spec, seed=0, camera_width=64, camera_height=48)) as world:
        start = world.pour_counts()
        assert start == {"particles": count, "in_bowl": 0, "in_source": count, "spilled": 0, "pour_ratio": 0.0}
        arm = scripted(world)
        assert arm.pick("cup", lift=0.15) == [JobStatus.SUCCEEDED] * 5
        assert world.pour_counts()["in_source"] == count  # the carry spills nothing
        bowl = world.objects["bowl"].pose().position
        over = arm.fk(np.array(world.arm.joints()))
        over[:3, 3] = (bowl[0] + offset_x, bowl[1], world.table.top_z + 0.16)
        assert arm.move_line(over, 2.0) is JobStatus.SUCCEEDED
        tilt = np.array(world.arm.joints())
        tilt[5] -= 2.2  # FRIDA pours by turning joint6
        assert arm.move_joints(tilt, 2.0) is JobStatus.SUCCEEDED
        world.step(1.5)
        return world.oracle("cup")


def test_a_tilt_over_the_bowl_lands_the_particles_in_it(scripted) -> None:
    verdict = pour(scripted, 0.0, 20)
    assert verdict["held"]
    assert verdict["in_source"] == 0
    assert verdict["pour_ratio"] >= 0.8
    assert verdict["in_bowl"] + verdict["spilled"] == 20


def test_a_tilt_beside_the_bowl_spills(scripted) -> None:
    verdict = pour(scripted, 0.25, 8)
    assert verdict["in_bowl"] == 0 and verdict["pour_ratio"] == 0.0
    assert verdict["spilled"] >= 7
