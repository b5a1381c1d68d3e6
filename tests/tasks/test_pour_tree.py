"""The pour tree on the fakes: the container must still be held after the pour, candidates are tried in order."""

from __future__ import annotations

from pathlib import Path

from frida_bt.runtime import run

TREE = Path(__file__).resolve().parents[2] / "trees" / "pour.yaml"


def test_a_container_lost_during_the_pour_fails_the_tree_with_grasp_slipped() -> None:
    # the pick reads the gripper twice (holding, still_holding); the third read is after the pour
    r = run(TREE, {"object": "bottle", "hold": 0.1}, backends="fake", inject="state=ok*2,slip")
    assert r.status == "FAILURE"
    assert (r.failure.kind.value, r.failure.code, r.failure.node) == ("POSTCONDITION", "GRASP_SLIPPED",
                                                                       "pour/held_or_let_go/still_held")


def test_an_unreachable_pour_pose_moves_on_to_the_next_candidate(tmp_path: Path) -> None:
    # move_to_pose calls: pick (approach, descend, lift), then the first pour pose is reached neither
    # in straight lines nor by the planned carry; the second holds
    trace = tmp_path / "pour.jsonl"
    r = run(TREE, {"object": "bottle", "hold": 0.1}, backends="fake",
            inject="move_to_pose=ok*3,fail:IK_FAILED*2,ok", trace=trace)
    assert r.status == "SUCCESS", r.failure
    assert "candidate 2 of 16 succeeded" in trace.read_text()


def test_a_blocked_straight_carry_falls_back_to_a_planned_one(tmp_path: Path) -> None:
    trace = tmp_path / "pour.jsonl"
    r = run(TREE, {"object": "bottle", "hold": 0.1}, backends="fake",
            inject="move_to_pose=ok*3,fail:CARTESIAN_INCOMPLETE,ok", trace=trace)
    assert r.status == "SUCCESS", r.failure
    text = trace.read_text()
    assert "candidate 1 of 16 succeeded" in text
    assert '"pour/pour_poses/pour_attempt/carry/carry_planned": "SUCCESS"' in text
