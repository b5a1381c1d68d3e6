"""A run leaves nothing behind in py_trees' process-global blackboard: 100 fake picks, the store as it was."""

from __future__ import annotations

from pathlib import Path

import py_trees

from frida_bt import load_tree, run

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
