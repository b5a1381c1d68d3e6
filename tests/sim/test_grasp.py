"""Physics sanity judged by the oracles: scripted grasps hold, drops and knock-overs read as such."""

from __future__ import annotations

import math

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.sim.objects import LIBRARY
from frida_bt.backends.sim.world import SimConfig, SimWorld

from .conftest import grasp_frame

pytestmark = pytest.mark.sim

GRASPABLE = sorted(k for k, spec in LIBRARY.items() if spec.graspable)


def one_object(kind: str, x: float = 0.05, y: float = -0.45, yaw: float = 0.3) -> SimWorld:
    spec = {"name": f"only_{kind}", "target": kind, "objects": [{"kind": kind, "x": x, "y": y, "yaw": yaw}]}
    return SimWorld(SimConfig(scene=spec, seed=0, camera_width=64, camera_height=48))


@pytest.mark.parametrize("kind", GRASPABLE)
def test_scripted_grasp_lifts_and_holds_for_2_s(kind: str, scripted) -> None:
    with one_object(kind) as world:
        arm = scripted(world)
        statuses = arm.pick(kind)
        assert statuses == [JobStatus.SUCCEEDED] * 5
        spec = LIBRARY[kind]
        if spec.shape == "cylinder" and spec.grasp == "side":
            assert world.gripper.state().width == pytest.approx(2 * spec.dimensions[0], abs=0.003)
        world.step(2.0)
        verdict = world.oracle(kind)
        assert verdict["lifted"], verdict
        assert verdict["held"], verdict
        assert verdict["held_for_s"] >= 2.0
        # Flat grasps close 1-2 mm above the table, as FRIDA's cutlery pick does: a
        # fingertip may graze it.  Nothing else may be touched.
        grazing = {"left_finger:table", "right_finger:table"} if spec.grasp == "flat" else set()
        assert set(verdict["arm_collisions"]) <= grazing
        assert verdict["knocked_over"] == []


def test_opening_the_gripper_drops_the_object_and_it_reads_as_not_held(scripted) -> None:
    with one_object("can") as world:
        arm = scripted(world)
        arm.pick("can")
        assert world.oracle("can")["held"]
        assert arm.open_gripper() is JobStatus.SUCCEEDED
        world.step(1.0)
        verdict = world.oracle("can")
        assert not verdict["held"]
        assert not verdict["lifted"]
        assert verdict["held_for_s"] == 0.0
        assert verdict["fell_off"] == []
        assert world.objects["can"].pose().position[2] < world.table.top_z + 0.061 + 0.005  # back on the table


def test_a_pushed_bottle_is_reported_knocked_over(scripted) -> None:
    with one_object("bottle", yaw=0.0) as world:
        assert world.oracle("bottle")["knocked_over"] == []
        arm = scripted(world)
        side = grasp_frame((0.15, -0.45, 0.15), np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
        high = side.copy()
        high[2, 3] += 0.10
        assert arm.move_pose(high, 2.0) is JobStatus.SUCCEEDED
        assert arm.move_line(side, 1.0) is JobStatus.SUCCEEDED
        arm.close_gripper()
        through = side.copy()
        through[0, 3] = -0.05  # sweep sideways through the bottle's top half
        arm.move_line(through, 0.8)
        world.step(1.5)
        verdict = world.oracle("bottle")
        assert verdict["knocked_over"] == ["bottle"]
        assert not verdict["placed_upright"]


def test_an_untouched_object_rests_upright_on_the_table_and_was_not_placed() -> None:
    with one_object("cup") as world:
        world.step(0.5)
        verdict = world.oracle("cup")
        assert verdict["rests_on"] == "table"
        assert verdict["placed_upright"] is None and verdict["placed_on"] is None and verdict["placed_ok"] is None
        assert verdict["knocked_over"] == [] and not verdict["lifted"] and verdict["clean"]


def test_a_scripted_place_reads_as_placed_upright_on_the_table(scripted) -> None:
    with one_object("can") as world:
        arm = scripted(world)
        assert arm.pick("can", lift=0.10) == [JobStatus.SUCCEEDED] * 5
        assert not world.oracle("can")["placed_upright"]
        carry = arm.fk(np.array(world.arm.joints()))
        carry[:2, 3] = (-0.10, -0.40)
        assert arm.move_line(carry, 2.0) is JobStatus.SUCCEEDED
        down = carry.copy()
        down[2, 3] -= 0.10 - 0.004  # 4 mm above where it was picked
        assert arm.move_line(down, 1.5) is JobStatus.SUCCEEDED
        assert arm.open_gripper() is JobStatus.SUCCEEDED
        back = down.copy()
        back[:3, 3] -= 0.10 * down[:3, 2]
        assert arm.move_line(back, 1.0) is JobStatus.SUCCEEDED
        world.step(0.5)
        verdict = world.oracle("can")
        assert verdict["placed_upright"] and verdict["placed_on"] == "table"
        assert not verdict["held"] and verdict["knocked_over"] == []
        x, y, _ = world.objects["can"].pose().position
        assert np.hypot(x + 0.10, y + 0.40) < 0.01


def test_a_bottle_on_the_shelf_board_is_picked_frontally(scripted) -> None:
    with SimWorld(SimConfig(scene="shelf", seed=1, camera_width=32, camera_height=24)) as world:
        assert world.shelf is not None and world.oracle("bottle")["rests_on"] == "shelf:1"
        arm = scripted(world)
        grasp = arm.grasp_pose("bottle")
        grasp[2, 3] = world.shelf.levels[1] + 0.09
        arm.grasp_pose = lambda name: grasp
        assert arm.pick("bottle", lift=0.08) == [JobStatus.SUCCEEDED] * 5
        world.step(2.0)
        verdict = world.oracle("bottle")
        assert verdict["lifted"] and verdict["held"] and verdict["held_for_s"] >= 2.0
        assert verdict["arm_collisions"] == []


@pytest.mark.slow
@pytest.mark.parametrize("kind", GRASPABLE)
def test_scripted_grasps_hold_across_seeded_poses(kind: str, scripted) -> None:
    rng = np.random.default_rng(11)
    failures = []
    for trial in range(5):
        # y from -0.42: a low side grasp puts the flange 25 cm nearer the base than the object;
        # closer in, the arm cannot fold that tight (the scripted IK finds no solution).
        x, y, yaw = float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.55, -0.42)), float(rng.uniform(0, 6.28))
        if kind == "mug":
            # A side grasp cannot close around the handle: turn it away from the arm
            # (the handle is on the mug's -x side), give or take 30 deg.
            yaw = math.atan2(y, x) + math.pi + float(rng.uniform(-0.5, 0.5))
        with one_object(kind, x, y, yaw) as world:
            arm = scripted(world)
            statuses = arm.pick(kind)
            world.step(2.0)
            verdict = world.oracle(kind)
            if statuses != [JobStatus.SUCCEEDED] * 5 or not (verdict["held"] and verdict["held_for_s"] >= 2.0):
                failures.append((trial, round(x, 3), round(y, 3), round(yaw, 2), verdict["lift_height"]))
    assert failures == []
