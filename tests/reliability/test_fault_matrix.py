"""The fault matrix on the fakes: every run ends by itself, typed, with nothing raised and the robot safe."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from frida_bt.bench import faults

TREES_DIR = Path(__file__).resolve().parents[2] / "trees"

KNOWN = {
    # Found by this matrix, left to the tree files: a detach that fails leaves the object attached in
    # the planning scene after the gripper let go of it, and pour's last hold check after a slip does not
    # detach the cup.
    "place detach_object=miss: attached but not held: ['bottle']",
    "place detach_object=fail:TIMEOUT: attached but not held: ['bottle']",
    "place detach_object=raise: attached but not held: ['bottle']",
    "place detach_object=hang: attached but not held: ['bottle']",
    "pour still_held=slip: attached but not held: ['cup']",
}


def _matrix(trees: str, kinds: str) -> dict:
    return faults.run(argparse.Namespace(trees=trees, kinds=kinds, trees_dir=TREES_DIR))


def test_every_cutlery_leaf_under_every_fault_ends_safe() -> None:
    out = _matrix("cutlery", ",".join(faults.KINDS))
    assert out["problems"] == []
    cutlery = out["trees"]["cutlery"]
    assert cutlery["runs"] == 56 and cutlery["at_named_pose"] == 56
    # The let-go both attempt trees share (back_off.yaml) detaches what is_attached finds attached;
    # a flat grasp attaches nothing, so on the cutlery path its detach is never reached.
    let_go = "from_pre_grasp/back_off/let_go_and_retreat/let_go/detach_if_attached/detach_object"
    assert cutlery["exercised_by_faults_only"] > 0
    assert cutlery["unreached"] == [f"cutlery_pick/flat_attempts/{a}/{let_go}" for a in ("as_estimated", "turned_180")]


@pytest.mark.slow
def test_the_whole_matrix_finds_only_the_known_problems() -> None:
    out = _matrix(",".join(faults.TREES), ",".join(faults.KINDS))
    assert set(out["problems"]) == KNOWN
    assert out["runs"] == 370
