"""my_robot's own tests: its trees validate, draw and run as their goldens say; its host fetches on the sim.

Tree paths are relative to this file (the frida_bt pytest plugin resolves them so),
so ``pytest my_robot/tests`` passes from any directory.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from py_trees.common import Status

from frida_bt.trees import validate_file
from my_robot.task_manager import fetch

TREES = ["../trees/tidy.yaml", "../trees/hand_over.yaml", "../trees/release.yaml"]


@pytest.mark.parametrize("tree", TREES + ["frida:pick.yaml", "frida:place.yaml"])
def test_every_tree_validates(tree: str, tree_path: Callable[[str], Path]) -> None:
    assert validate_file(tree_path(tree)) == []


@pytest.mark.parametrize("tree", ["../trees/tidy.yaml", "../trees/hand_over.yaml"])
def test_render_matches_golden(tree: str, tree_render_snapshot: Callable[..., str]) -> None:
    drawn = tree_render_snapshot(tree)
    assert "pick" in drawn.splitlines()[1] or "pick" in drawn


def test_tidy_picks_then_places_beside_the_cup(tree_trace_snapshot: Callable[..., Any]) -> None:
    run = tree_trace_snapshot("../trees/tidy.yaml", {"object": "bottle", "close_to": "cup"}, name="success")
    assert run.status == "SUCCESS", run.result.failure
    assert run.ticked("tidy/pick_and_place/place/object_on_table")
    assert run.result.outputs["picked"].object_name == "bottle"


def test_tidy_tries_the_pick_and_place_again_after_a_failed_place(tree_trace_snapshot: Callable[..., Any]) -> None:
    # no place point from either look the first time: the whole pick-and-place runs again and then succeeds
    run = tree_trace_snapshot("../trees/tidy.yaml", {"object": "bottle"}, inject="place_points=miss*2,ok",
                              name="place_retried")
    assert run.status == "SUCCESS", run.result.failure
    ends = [rec["status"]["tidy/pick_and_place"] for rec in run.records
            if rec.get("kind") == "tick" and "tidy/pick_and_place" in rec.get("status", {})]
    assert ends == ["FAILURE", "SUCCESS"]


def test_hand_over_releases_the_object(tree_trace_snapshot: Callable[..., Any]) -> None:
    run = tree_trace_snapshot("../trees/hand_over.yaml", {"object": "bottle"}, name="success")
    assert run.status == "SUCCESS", run.result.failure
    assert run.ticked("hand_over/offer") and run.ticked("hand_over/release/detach_object")


def test_the_host_fetches_with_frida_pick_on_the_fakes() -> None:
    served = fetch("bottle")
    assert served.status == Status.SUCCESS, served.failure
    assert served.said == ["fetching the bottle", "got the bottle"]
    assert served.picked.object_name == "bottle" and served.failure is None


def test_the_host_reports_why_frida_pick_failed() -> None:
    served = fetch("unicorn")
    assert served.status == Status.FAILURE and served.said == ["fetching the unicorn"]
    assert served.failure.code == "OBJECT_NOT_FOUND"


@pytest.mark.sim
def test_the_host_fetches_the_bottle_in_the_kitchen_on_the_sim() -> None:
    served = fetch("bottle", backend="sim", seed=3)
    assert served.status == Status.SUCCESS, served.failure
    assert served.oracle["lifted"] and served.oracle["held"]  # ground truth, not the tree's own word
