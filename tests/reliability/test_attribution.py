"""The run reports the failure that caused it, with the chain of failures after it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from frida_bt import run
from frida_bt.cli import main
from frida_bt.types import Code

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
LOOK = "pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/first_look"
ATTEMPT = f"{LOOK}/undisturbed/grasp_configs/frontal_first/frontal_grasps/grasps/grasp_attempt"


def test_a_failing_move_reports_the_first_move_not_the_way_back() -> None:
    result = run(PICK, {"object": "bottle"}, backends="fake", inject="move_joints=fail:PLAN_FAILED")
    assert result.failure is not None
    assert (result.failure.code, result.failure.node) == (Code.PLAN_FAILED, f"{LOOK}/table_stare")
    nodes = [r.failure.node for r in result.failures if r.failure.code == Code.PLAN_FAILED]
    assert nodes[0] == f"{LOOK}/table_stare"
    assert nodes[1:] == ["pick/pick_or_recover/on_failure/safe_pose/to_nav_pose/to_pose"] * 5  # return_attempts
    assert not any(r.recovered for r in result.failures)


def test_a_collision_at_lift_is_reported_as_a_collision() -> None:
    # move_to_pose: pre_grasp, descend, then lift and every later pose move collide.
    result = run(PICK, {"object": "bottle"}, backends="fake", inject="move_to_pose=ok,ok,fail:COLLISION")
    assert result.failure is not None
    assert (result.failure.code, result.failure.node) == (Code.COLLISION, f"{ATTEMPT}/grasp/from_pre_grasp/take/lift")
    codes = [r.failure.code for r in result.failures]
    assert Code.GUARD_FAILED in codes and "OBJECT_DISTURBED" in codes  # the consequences, kept in the chain


def test_a_recovered_failure_is_marked_and_is_not_the_cause() -> None:
    result = run(PICK, {"object": "bottle"}, backends="fake", inject="detect=miss,ok")
    assert result.ok and result.failure is None
    miss = [r for r in result.failures if r.failure.code == Code.OBJECT_NOT_FOUND]
    assert len(miss) == 1 and miss[0].recovered


def test_run_json_lists_the_chain(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.json"
    assert main(["run", str(PICK), "object=bottle", "-b", "fake", "-q", "--json", str(out),
                 "--inject", "move_joints=fail:PLAN_FAILED"]) == 1
    data = json.loads(out.read_text())
    assert data["failure"]["node"] == f"{LOOK}/table_stare"
    first = next(f for f in data["failures"] if f["code"] == "PLAN_FAILED")
    assert first == {**data["failure"], "recovered": False}
    assert data["failures"][-1]["node"].endswith("/to_nav_pose/to_pose")
