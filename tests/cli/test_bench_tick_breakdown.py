"""``frida-bt bench tick --breakdown``: the structure of the per-kind overhead, never its speed."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from frida_bt import trees
from frida_bt.bench import _tick_breakdown, tick
from frida_bt.cli import main

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
PICK_PATH_KINDS = {"root": 1, "if": 1, "guard": 1, "condition_leaves": 1, "switch": 1, "try_each": 1,
                   "action_leaves": 1}
"""frida's own nodes on pick's steady path: the root, cutlery_or_gpd, undisturbed, disturbed,
grasp_configs, grasps and close_gripper (the other 12 visited are py_trees' sequences, selectors, an inverter)."""


def _bench_args(*flags: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    tick.add_arguments(parser)
    return parser.parse_args(["--tree", str(PICK), "object=bottle", *flags])


def test_breakdown_shares_add_up_to_the_overhead(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "tick", "--tree", str(PICK), "object=bottle", "--blocks", "2", "--ticks", "5",
                 "--breakdown", "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    part = data["breakdown"]
    assert part["nodes_on_path"] == PICK_PATH_KINDS
    # one share per kind (the control apart), and the walk of the whole tree
    assert set(part["us_per_tick"]) == {*PICK_PATH_KINDS, _tick_breakdown.WALK}
    assert sum(part["nodes_on_path"].values()) <= data["visited_per_tick"]
    # What the swaps explain plus what they do not is the root tick's overhead, and with the walk
    # the whole tick's (up to the rounding of each figure).
    rounding = 0.001 * (len(PICK_PATH_KINDS) + 3)
    kinds = sum(part["us_per_tick"][k] for k in PICK_PATH_KINDS)
    assert kinds + part["unattributed_us"] == pytest.approx(part["root_tick_overhead_us"], abs=rounding)
    explained = sum(part["us_per_tick"].values()) + part["unattributed_us"]
    assert explained == pytest.approx(part["overhead_us"], abs=rounding)
    assert (part["blocks"], part["ticks"]) == (2, 5)
    assert part["frida_root_tick_us"] > 0 and part["py_trees_root_tick_us"] > 0
    assert isinstance(part["noise_floor_us"], float) and isinstance(part["trace_attached_us"], float)


def test_without_leaves_no_frida_node_of_that_kind_on_the_path() -> None:
    args = _bench_args("--warmup", "5")
    params = trees.parse_cli_params(trees.load_spec(args.tree), args.params)
    root, tree, _ = tick._frida_tree(args, params)
    for name in PICK_PATH_KINDS:
        seen = tick._steady(tree, 1).seen
        before = len(seen)
        _tick_breakdown.without(tree, seen, name)
        after = tick._steady(tree, 1).seen
        assert len(after) == before  # the same visits: the swap kept the steady tick
        assert name not in _tick_breakdown.kinds_on_path(tree.root, after)
    # every kind swapped out: the steady path is py_trees' own nodes only, still RUNNING
    assert _tick_breakdown.kinds_on_path(tree.root, tick._steady(tree, 1).seen) == {}
    assert tree.root.status.value == "RUNNING" and tree.root is not root


def test_a_traced_copy_records_its_ticks_and_leaves_the_stream_as_it_was() -> None:
    import py_trees

    args = _bench_args("--warmup", "5")
    params = trees.parse_cli_params(trees.load_spec(args.tree), args.params)
    _, _, hang = tick._frida_tree(args, params)
    stream = py_trees.blackboard.Blackboard.activity_stream
    traced = _tick_breakdown.Traced(*tick._steady_frida(args, params, hang))
    assert py_trees.blackboard.Blackboard.activity_stream is stream  # as it was, outside the copy's blocks
    traced.block(3)
    traced.block(3)
    records = traced.trace.records  # the last block's
    assert [r["tick"] for r in records] == [0, 1, 2] and all(r["kind"] == "tick" for r in records)
    assert py_trees.blackboard.Blackboard.activity_stream is stream
