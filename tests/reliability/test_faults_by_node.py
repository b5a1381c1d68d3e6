"""--inject NODE=...: a leaf name, a node's name or the last segments of its path pick exactly that node's calls."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from frida_bt import run
from frida_bt.backends.caller import Caller, calling
from frida_bt.backends.inject import Injected, script_for_real_backends
from frida_bt.cli import main
from frida_bt.clock import SimClock
from frida_bt.errors import BackendError
from frida_bt.types import Code, GripperState

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
FRONTAL = "frontal_grasps/grasps/grasp_attempt/grasp/from_pre_grasp/take"


def _failing(result: Any, code: str) -> set[str]:
    return {r.failure.node for r in result.failures if r.failure.code == code}


def test_a_leaf_name_faults_only_that_leafs_calls() -> None:
    # approach, move_to_grasp and lift all call move_to_pose; only the lift collides.
    result = run(PICK, {"object": "bottle"}, backends="fake", inject="lift=fail:COLLISION")
    assert result.failure is not None and result.failure.code == Code.COLLISION
    collided = _failing(result, Code.COLLISION)
    assert collided and all(node.endswith("/take/lift") for node in collided)
    assert not _failing(result, Code.IK_FAILED)


def test_the_most_specific_entry_wins_and_a_node_name_picks_one_of_two_same_type_leaves() -> None:
    result = run(PICK, {"object": "bottle"}, backends="fake",
                 inject=f"lift=ok;{FRONTAL}/lift=fail:COLLISION,ok;pre_grasp=ok")
    collided = _failing(result, Code.COLLISION)
    assert len(collided) == 1 and next(iter(collided)).endswith(f"{FRONTAL}/lift")
    assert result.ok  # the second frontal candidate's lift is ok again


def test_a_node_name_is_not_its_type() -> None:
    # 'pre_grasp' and 'retreat' are both approach leaves: only pre_grasp fails.
    result = run(PICK, {"object": "bottle"}, backends="fake", inject="pre_grasp=fail:IK_FAILED")
    assert {n.rsplit("/", 1)[-1] for n in _failing(result, Code.IK_FAILED)} == {"pre_grasp"}


def test_an_entry_that_names_no_node_is_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(PICK), "object=bottle", "-b", "fake", "-q", "--inject", "lfit=fail:COLLISION"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --inject: 'lfit' names no call and no node of the tree; did you mean 'lift'?")


class _Gripper:
    def state(self) -> GripperState:
        return GripperState(0.04, True, True)


def test_object_in_gripper_can_be_faulted_on_a_real_backend() -> None:
    script = script_for_real_backends("object_in_gripper=slip,fail:GRASP_FAILED")
    gripper = Injected(_Gripper(), script, SimClock())
    holding = Caller("pick/x/grasp/holding", "object_in_gripper")
    assert gripper.state().contact  # not from that node: as it is
    with calling(holding):
        assert gripper.state() == GripperState(0.04, False, True)
        with pytest.raises(BackendError, match="GRASP_FAILED"):
            gripper.state()
    assert script_for_real_backends("state=slip") is not None


def test_a_slip_seen_by_one_check_is_recovered_by_the_next_candidate() -> None:
    # object_in_gripper leaves: holding (ok), still_holding (slip), then the next candidate (ok).
    result = run(PICK, {"object": "bottle"}, backends="fake", inject="object_in_gripper=ok,slip,ok")
    assert result.ok
    slipped = [r for r in result.failures if r.failure.code == Code.GRASP_SLIPPED]
    assert len(slipped) == 1 and slipped[0].recovered
