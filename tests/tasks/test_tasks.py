"""End-to-end cutlery, go_to_hand and pick-and-place on the sim, judged by ground truth."""

from __future__ import annotations

import math

import pytest

from frida_bt.constants import SAFETY_HEIGHT

pytestmark = pytest.mark.sim


def test_cutlery_spoon_flat_grasp_lifts_it(run_task) -> None:
    run = run_task("pick.yaml", scene="cutlery", object="spoon")
    r = run.result
    assert r.status == "SUCCESS", r.failure
    assert r.outputs["pick_result"].object_name == "spoon"
    assert r.oracle["target"] == "spoon"
    assert r.oracle["held"]
    assert r.oracle["lift_height"] >= SAFETY_HEIGHT


def test_go_to_hand_stands_off_from_the_hand_point(run_task) -> None:
    hand = (0.1, -0.5, 0.35)
    run = run_task("go_to_hand.yaml", point=list(hand), offset=0.1)
    r = run.result
    assert r.status == "SUCCESS", r.failure
    tcp = run.world.tcp_pose().position
    assert math.dist(tcp, hand) == pytest.approx(0.1, abs=0.02)
    assert r.oracle["arm_collisions"] == []


@pytest.mark.slow
def test_pick_and_place_can_ends_upright_on_the_table(run_task) -> None:
    run = run_task("manipulation.yaml", seed=1, task_type="pick_and_place", object="can")
    r = run.result
    assert r.status == "SUCCESS", r.failure
    assert r.oracle["target"] == "can"
    assert r.oracle["placed_upright"] and r.oracle["placed_on"] == "table"
    assert r.oracle["held_objects"] == []
    assert run.arm_near("table_stare")


@pytest.mark.slow
def test_pour_cup_into_bowl_with_particles(run_task) -> None:
    run = run_task("pour.yaml", scene="pour", seed=1000, object="cup")
    r = run.result
    assert r.status == "SUCCESS", r.failure
    assert r.oracle["pour_ratio"] >= 0.9
    assert r.oracle["spilled"] <= 1
    assert r.oracle["held"]
