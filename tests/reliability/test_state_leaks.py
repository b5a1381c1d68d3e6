"""A run leaves nothing behind in py_trees' process-global blackboard: 100 fake picks, the store as it was."""

from __future__ import annotations

from pathlib import Path

import py_trees

from frida_bt import load_tree, run
from frida_bt.trees.decorators import Guard

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
STORE = py_trees.blackboard.Blackboard


def _store() -> tuple[set[str], set[str], set[str]]:
    return set(STORE.storage), set(STORE.metadata), set(STORE.clients)


def test_a_hundred_picks_leave_the_store_as_it_was() -> None:
    before = _store()
    for seed in range(100):
        result = run(PICK, {"object": "bottle"}, backends="fake", seed=seed,
                     inject="detect=miss,ok" if seed % 2 else None)
        assert result.ok and "pick_result" in result.outputs  # the outputs are read before the keys go
    assert _store() == before


def test_a_tree_the_caller_loaded_stays_the_callers() -> None:
    root = load_tree(PICK, object="bottle")
    result = run(root, backends="fake")
    assert result.ok and root.outputs()["pick_result"] == result.outputs["pick_result"]


def test_the_trees_own_nodes_use_the_blackboard_through_clients() -> None:
    # py_trees' activity stream sees what goes through a client, and nothing that reads
    # Blackboard.storage behind it: the root's start, its outputs and a guard's failure check.
    STORE.enable_activity_stream()
    try:
        root = load_tree(PICK, object="bottle")
        result = run(root, backends="fake", inject="grasps=miss*3")
        seen = {(i.client_name, i.key, i.activity_type) for i in STORE.activity_stream.data}
    finally:
        STORE.disable_activity_stream()
    assert result.failure is not None and result.failure.code == "NO_GRASP"
    last_failure, pick_result = root.key("last_failure"), root.key("pick_result")
    assert ("pick", last_failure, "UNSET") in seen  # the root clears it as the run starts
    assert ("pick", pick_result, "NO_KEY") in seen  # outputs() looked and found no pick_result
    guards = {n.name for n in root.iterate() if isinstance(n, Guard)}
    assert guards and any(c in guards and k == last_failure for c, k, _ in seen)  # a guard's check
