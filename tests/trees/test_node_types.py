"""The node-type registry and the types added through it: if/then/else, and a plugin's own type."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from frida_bt.trees import load_tree, validate_file
from frida_bt.trees.nodetypes import NODE_TYPES, NodeType
from frida_bt.trees.nodetypes.base import pass_through
from frida_bt.trees.render import render
from frida_bt.trees.schema import json_schema

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


def tick(root, n: int) -> list[Status]:
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup()
    out = []
    for _ in range(n):
        tree.tick()
        out.append(root.status)
    return out


def find(root, name: str):
    return next(node for node in root.iterate() if node.name == name)


IF = """\
tree: t
root:
  if:
    if: {t_script: {name: cond, ticks: [R, COND]}}
    then: {t_script: {name: on_yes, ticks: [R, S]}}
OTHER
"""


def if_tree(cond: str, other: str) -> str:
    return IF.replace("COND", cond).replace("OTHER", other)


def test_if_runs_then_when_the_condition_succeeds(write) -> None:
    root = load_tree(write(if_tree("S", "    else: {t_script: {name: on_no}}")))
    assert tick(root, 3) == [R, R, S]
    assert find(root, "on_no").log == []
    assert find(root, "cond").log == ["init", "term:SUCCESS"]  # settled once, not re-checked while 'then' ran


def test_if_runs_else_when_the_condition_fails(write) -> None:
    root = load_tree(write(if_tree("F", "    else: {t_script: {name: on_no, ticks: [F]}}")))
    assert tick(root, 2) == [R, F]
    assert find(root, "on_yes").log == [] and find(root, "on_no").log == ["init", "term:FAILURE"]
    assert root.last_failure().node == "if/on_no"


def test_if_without_else_fails_when_the_condition_fails(write) -> None:
    root = load_tree(write(if_tree("F", "")))
    assert tick(root, 2) == [R, F]
    assert find(root, "on_yes").log == []


def test_if_needs_its_condition_and_then(write) -> None:
    path = write("tree: t\nroot:\n  if:\n    then: t_script\n")
    assert [f"{p.mark.line}:{p.mark.column}: {p.message}" for p in validate_file(path)] == \
        ["3:3: 'if' needs a 'if:' node"]
    path = write("tree: t\nroot:\n  if:\n    if: t_script\n    then: t_script\n    els: t_script\n", "els.yaml")
    assert [f"{p.mark.line}:{p.mark.column}: {p.message}" for p in validate_file(path)] == \
        ["6:5: unknown field 'els' of 'if' (did you mean 'else'?)"]


def test_then_reads_what_the_condition_wrote_and_else_may_not(write) -> None:
    path = write("tree: t\nroot:\n  if:\n    if: t_probe: {label: x}\n    then: t_refine\n    else: t_refine\n"
                 .replace("t_probe: {label: x}", "{t_probe: {label: x}}"))
    (p,) = validate_file(path)
    assert p.mark.line == 6 and "'if/t_refine_2' (input 'target') reads 't_target' before it is written" in p.message


def test_render_labels_if_edges(write) -> None:
    path = write(if_tree("S", "    else: {t_script: {name: on_no}}"))
    drawn = render(path, "mermaid")
    assert "-->|if| if_cond" in drawn and "-->|then| if_on_yes" in drawn and "-->|else| if_on_no" in drawn


def test_the_schema_is_generated_from_the_node_types() -> None:
    defs = json_schema()["$defs"]
    assert set(NODE_TYPES.names()) <= set(defs)
    if_body = defs["if"]["properties"]["if"]
    assert if_body["required"] == ["if", "then"] and {"if", "then", "else"} <= set(if_body["properties"])


def test_a_plugin_adds_a_node_type_in_one_registration(write) -> None:
    """A node type is one declaration: loading, checking, data flow, building and drawing follow from it."""
    class Twice(py_trees.decorators.Repeat):
        pass

    if "twice" not in NODE_TYPES:
        NODE_TYPES.add("twice", NodeType(
            "twice", "run the child twice", ("child",), pass_through,
            lambda builder, p, kids: Twice(p.name, kids[0], num_success=2), classes=(Twice,),
            label=lambda node: "twice!"))
    root = load_tree(write("tree: t\nroot:\n  twice: {child: {t_script: {name: leaf}}}\n"))
    assert tick(root, 2) == [R, S]
    assert find(root, "leaf").log.count("init") == 2
    assert "twice!" in render(root, "mermaid")
    bad = write("tree: t\nroot:\n  twice: {child: t_script, times: 3}\n", "bad.yaml")
    assert [p.message for p in validate_file(bad)] == ["unknown field 'times' of 'twice'"]


SWITCH = """\
tree: t
params:
  mode: {type: str, default: top}
root:
  switch:
    value: $mode
    cases:
      top: {t_script: {name: on_top, ticks: [R, S]}}
      side: {t_script: {name: on_side}}
    default: {t_script: {name: other, ticks: [F]}}
"""


@pytest.mark.parametrize("mode,ran,statuses", [("top", "on_top", [R, S]), ("side", "on_side", [S]),
                                               ("nope", "other", [F])])
def test_switch_runs_the_case_of_its_value(write, mode: str, ran: str, statuses: list) -> None:
    root = load_tree(write(SWITCH), {"mode": mode})
    assert tick(root, len(statuses)) == statuses
    assert [n.name for n in root.iterate() if getattr(n, "log", None)] == [ran]


def test_switch_without_a_matching_case_or_default_fails(write) -> None:
    root = load_tree(write(SWITCH.replace("    default: {t_script: {name: other, ticks: [F]}}\n", "")),
                     {"mode": "nope"})
    assert tick(root, 1) == [F]


def test_switch_on_the_last_failures_code(write) -> None:
    path = write("tree: t\nroot:\n  selector:\n    - t_script: {name: first, ticks: [F]}\n"
                 "    - switch:\n        match: failure\n        cases:\n"
                 "          GRASP_SLIPPED: {t_script: {name: slipped}}\n"
                 "          INJECTED: {t_script: {name: injected}}\n")
    root = load_tree(path)
    assert tick(root, 1) == [S]
    assert find(root, "injected").log == ["init", "term:SUCCESS"] and find(root, "slipped").log == []
    assert 'switch on failure' in render(path, "mermaid") and "-->|INJECTED|" in render(path, "mermaid")


def test_switch_case_codes_are_checked(write) -> None:
    path = write("tree: t\nroot:\n  switch:\n    match: failure\n    cases:\n      GRASP_SLIPED: t_script\n")
    (p,) = validate_file(path)
    assert (p.mark.line, p.mark.column) == (6, 7)
    assert p.message == ("field 'case' of 'switch': unknown failure code 'GRASP_SLIPED' "
                         "(did you mean 'GRASP_SLIPPED'?)")
