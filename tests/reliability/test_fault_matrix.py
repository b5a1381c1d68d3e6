"""The fault matrix: every run ends by itself, typed, with nothing raised and the robot safe.

On the fakes the cutlery tree's whole matrix runs by default and every tree's with ``-m slow``; on
the sim (``-m slow``) every leaf of pick, place, pour and cutlery is faulted once, the kinds taken in turn.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import pytest

from frida_bt.backends import sim_available
from frida_bt.bench import faults

TREES_DIR = Path(__file__).resolve().parents[2] / "trees"


def _matrix(trees: str, kinds: str = ",".join(faults.KINDS), trees_dir: Path = TREES_DIR, **flags: object) -> dict:
    return faults.run(argparse.Namespace(trees=trees, kinds=kinds, trees_dir=trees_dir, **flags))


def test_every_cutlery_leaf_under_every_fault_ends_safe() -> None:
    out = _matrix("cutlery")
    assert out["problems"] == []
    cutlery = out["trees"]["cutlery"]
    assert cutlery["runs"] == 56 and cutlery["at_named_pose"] == 56
    # The let-go both attempt trees share (back_off.yaml) detaches what is_attached finds attached;
    # a flat grasp attaches nothing, so on the cutlery path its detach is never reached.
    let_go = "from_pre_grasp/back_off/let_go_and_retreat/let_go/detach_if_attached/detach_object"
    assert cutlery["exercised_by_faults_only"] > 0
    assert cutlery["unreached"] == [f"cutlery_pick/flat_attempts/{a}/{let_go}" for a in ("as_estimated", "turned_180")]
    # The recovery branches are reported by their top node (e.g. a flat attempt's back-off), each one
    # a node that ran only under faults below a node that ran in the clean run too.
    branches = cutlery["recovery_branches"]
    assert branches and set(branches) <= set(cutlery["exercised"])
    assert all(b.rpartition("/")[0] not in cutlery["exercised"] for b in branches)
    assert all(any(e == b or e.startswith(b + "/") for b in branches) for e in cutlery["exercised"])


def test_a_leaf_added_to_a_tree_file_is_in_the_matrix(tmp_path: Path) -> None:
    trees = tmp_path / "trees"
    shutil.copytree(TREES_DIR, trees)
    cutlery = trees / "cutlery.yaml"
    text = cutlery.read_text()
    first = "      - move_joints:"
    assert first in text
    cutlery.write_text(text.replace(first, "      - open_gripper: {name: open_first}\n" + first, 1))
    before = _matrix("cutlery", "fail,hang,slip")["trees"]["cutlery"]
    after = _matrix("cutlery", "fail,hang,slip", trees_dir=trees)
    assert after["trees"]["cutlery"]["leaves"] == sorted([*before["leaves"], "open_first"])
    assert after["trees"]["cutlery"]["runs"] == before["runs"] + 3  # fail, hang, and slip: it reads the gripper
    assert after["problems"] == []


def test_one_kind_per_leaf_takes_the_kinds_in_turn() -> None:
    leaves = [("detect", False), ("close_gripper", True), ("lift", False), ("holding", True)]
    assert faults.faults_of(leaves, ["fail", "hang", "slip"], diagonal=True) == [
        ("detect", "fail"), ("close_gripper", "hang"), ("lift", "fail"), ("holding", "fail")]
    assert len(faults.faults_of(leaves, ["fail", "hang", "slip"])) == 2 + 3 + 2 + 3


@pytest.mark.parametrize(("tree", "script"), [
    ("place", "detach_object=miss"), ("place", "detach_object=raise"), ("place", "detach_object=hang"),
    ("pour", "still_held=slip")])
def test_an_object_the_hand_let_go_is_not_left_attached(tree: str, script: str) -> None:
    # Found by the matrix: a failed detach in place, and pour's last hold check after a slip, left the
    # object attached in the planning scene to a hand that no longer held it.
    with faults._short_deadlines():
        verdict = faults._one(TREES_DIR, tree, script)
    assert verdict["problems"] == []
    assert verdict["outcome"] == ("SUCCESS" if tree == "place" else "FAILURE GRASP_SLIPPED")


@pytest.mark.slow
def test_the_whole_matrix_on_the_fakes_ends_safe() -> None:
    out = _matrix(",".join(faults.TREES))
    assert out["problems"] == []
    for tree, m in out["trees"].items():
        assert m["runs"] >= 4 * len(m["leaves"]), tree  # fail, timeout, exception, hang; slip where it applies
        assert m["at_named_pose"] == m["runs"], tree


@pytest.mark.slow
@pytest.mark.sim
@pytest.mark.skipif(not sim_available(), reason="needs the sim backend")
def test_every_leaf_faulted_once_on_the_sim_ends_safe() -> None:
    out = _matrix(",".join(faults.TREES), backend="sim", one_kind_per_leaf=True)
    assert out["problems"] == []
    for tree, m in out["trees"].items():
        assert m["runs"] + m["skipped"] == len(m["leaves"]) and m["skipped"] <= 2, tree  # a place whose pick missed
        assert m["recovery_branches"], tree
