"""End-to-end pick on the sim: trees/pick.yaml on the GPD path, judged by the world's oracle."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt.constants import SAFETY_HEIGHT
from frida_bt.types import Code

pytestmark = pytest.mark.sim

BENCH_SCENES = Path(__file__).resolve().parents[2] / "frida_bt" / "bench" / "scenes"


def test_pick_bottle_default_scene_lifts_and_holds(run_task) -> None:
    run = run_task("pick.yaml", object="bottle")
    r = run.result
    assert r.status == "SUCCESS", r.failure
    assert r.outputs["pick_result"].object_name == "bottle"
    assert r.oracle["target"] == "bottle"
    assert r.oracle["lifted"] and r.oracle["held"]
    assert r.oracle["lift_height"] >= SAFETY_HEIGHT
    assert r.oracle["knocked_over"] == []
    assert run.arm_near("nav_pose")


def test_absent_object_fails_with_object_not_found_in_nav_pose(run_task) -> None:
    run = run_task("pick.yaml", object="bowl", detect_attempts=1)
    r = run.result
    assert r.status == "FAILURE"
    assert r.failure.code == Code.OBJECT_NOT_FOUND
    assert r.failure.node.endswith("detect")
    assert r.oracle["held_objects"] == []
    assert run.arm_near("nav_pose")


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "seed"), [("can", 100), ("cup", 100), ("mug", 101)])
def test_pick_single_object_of_each_kind(run_task, kind: str, seed: int) -> None:
    run = run_task("pick.yaml", scene=str(BENCH_SCENES / f"pick_{kind}.yaml"), seed=seed, object=kind)
    r = run.result
    assert r.status == "SUCCESS", r.failure
    assert r.oracle["target"] == kind
    assert r.oracle["lifted"] and r.oracle["held"]
