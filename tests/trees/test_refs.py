"""Failure codes and node names a tree writes as text are checked: located errors with a guess."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt.codes import CODES, is_code
from frida_bt.trees import validate_file
from frida_bt.types import Code

REPO_TREES = Path(__file__).resolve().parents[2] / "trees"


def at(path, line: int, token: str) -> str:
    text = path.read_text().splitlines()[line - 1]
    return f"{path}:{line}:{text.index(token) + 1}"


def problems(path) -> list[str]:
    return [f"{p.mark}: {p.message}" for p in validate_file(path)]


def test_every_built_in_code_is_registered_with_a_doc() -> None:
    built_in = [v for k, v in vars(Code).items() if not k.startswith("_") and isinstance(v, str)]
    assert built_in and all(is_code(c) for c in built_in)
    assert all(CODES.get(c) for c in built_in)  # each says what it means
    assert is_code("OBJECT_DISTURBED")          # registered by the behaviour that records it


def test_a_misspelt_code_is_located_with_a_guess(write) -> None:
    path = write("tree: t\nroot:\n  selector:\n    - open_gripper\n"
                 "    - failure_is: {codes: [GRASP_SLIPPED, OBJECT_DISTURBD]}\n")
    (p,) = validate_file(path)
    assert f"{p.mark}: {p.message}" == (f"{at(path, 5, 'OBJECT_DISTURBD')}: field 'codes' of 'failure_is': "
                                        "unknown failure code 'OBJECT_DISTURBD' (did you mean 'OBJECT_DISTURBED'?)")
    assert "GRASP_SLIPPED" in p.hint and "frida_bt.codes" in p.hint


@pytest.mark.parametrize("node,token", [
    ("fail_with: {code: NOT_RETURND}", "NOT_RETURND"),
    ("scene_undisturbed: {codes: [COLLISON]}", "COLLISON"),
    ("try_each: {candidates: grasps, item: grasp, exhausted_code: NO_GRASPS, child: open_gripper}", "NO_GRASPS"),
])
def test_every_field_that_names_a_code_is_checked(write, node: str, token: str) -> None:
    path = write(f"tree: t\nroot:\n  sequence:\n    - generate_grasps\n    - {node}\n")
    found = [m for m in problems(path) if "unknown failure code" in m]
    assert found and found[0].startswith(at(path, 5, token)), problems(path)


def test_a_code_from_a_param_is_checked_once_bound(write) -> None:
    path = write("tree: t\nparams:\n  code: {type: str, default: NOPE}\nroot:\n  fail_with: {code: $code}\n")
    assert any("unknown failure code 'NOPE'" in m for m in problems(path))


def test_a_misspelt_node_reference_is_located_with_a_guess(write) -> None:
    path = write("tree: t\nroot:\n  selector:\n    - sequence:\n        name: grasp\n        children:\n"
                 "          - open_gripper: {name: pre_grasp}\n"
                 "    - failure_is: {at: [pre_grasp, pre_grsp]}\n")
    (p,) = validate_file(path)
    assert f"{p.mark}: {p.message}" == (f"{at(path, 8, 'pre_grsp')}: field 'at' of 'failure_is': "
                                        "no node of the tree is named 'pre_grsp' (did you mean 'pre_grasp'?)")


def test_node_references_resolve_across_includes(write) -> None:
    write("tree: inner\nroot:\n  sequence:\n    - open_gripper: {name: deep_inside}\n", "inner.yaml")
    path = write("tree: t\nroot:\n  selector:\n    - include: {tree: inner.yaml}\n"
                 "    - failure_is: {at: [deep_inside, deep_insde]}\n")
    assert problems(path) == [f"{at(path, 5, 'deep_insde')}: field 'at' of 'failure_is': no node of the tree "
                              "is named 'deep_insde' (did you mean 'deep_inside'?)"]


def test_the_packaged_trees_name_only_real_nodes_and_codes() -> None:
    for tree in sorted(REPO_TREES.glob("*.yaml")):
        assert validate_file(tree) == [], tree
