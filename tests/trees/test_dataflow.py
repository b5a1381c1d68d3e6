"""The read-before-write analysis on each construct: what counts as written, and on which paths."""

from __future__ import annotations

import pytest

from frida_bt.trees import load_spec, load_tree, validate_file

PROBE = "{t_probe: {label: x}}"


def reads_before_write(write, root: str, header: str = "") -> list[str]:
    """The keys reported as read before written for a tree with ``root`` (one line of YAML flow)."""
    path = write(f"tree: t\n{header}root: {root}\n")
    return [p.message.split(" reads '")[1].split("'")[0] for p in validate_file(path) if " reads '" in p.message]


@pytest.mark.parametrize("root, missing", [
    # a sequence threads what its children wrote
    (f"{{sequence: [{PROBE}, t_plan]}}", []),
    # a selector's second child starts from the first child's *failure*: nothing written
    (f"{{selector: [{PROBE}, t_plan]}}", ["t_target"]),
    # after a selector only the keys written by every child count
    (f"{{sequence: [{{selector: [{PROBE}, t_script]}}, t_plan]}}", ["t_target"]),
    # invert swaps: after invert(probe) succeeds, the probe failed
    (f"{{sequence: [{{invert: {{child: {PROBE}}}}}, t_plan]}}", ["t_target"]),
    # ...and the selector's next child after a failed invert(probe) runs after the probe succeeded
    (f"{{selector: [{{invert: {{child: {PROBE}}}}}, t_plan]}}", []),
    # force_success merges both outcomes
    (f"{{sequence: [{{force_success: {{child: {PROBE}}}}}, t_plan]}}", ["t_target"]),
    # retry and timeout keep their child's sets
    (f"{{sequence: [{{retry: {{attempts: 2, child: {PROBE}}}}}, {{timeout: {{seconds: 1, child: t_plan}}}}]}}", []),
    # a guard's child runs after its condition succeeded
    (f"{{guard: {{when: {PROBE}, child: t_plan}}}}", []),
    (f"{{sequence: [{{guard: {{when: t_check, child: {PROBE}}}}}, t_plan]}}", []),
    # parallel siblings cannot count on each other; after policy all, all of them wrote
    (f"{{parallel: [{PROBE}, t_plan]}}", ["t_target"]),
    (f"{{sequence: [{{parallel: [{PROBE}, t_script]}}, t_plan]}}", []),
    (f"{{sequence: [{{parallel: {{policy: one, children: [{PROBE}, t_script]}}}}, t_plan]}}", ["t_target"]),
    # try_each writes its item inside its child, and reads its candidates
    (f"{{sequence: [{PROBE}, t_plan, {{try_each: {{candidates: t_cands, item: t_cand, child: t_use}}}}]}}", []),
    ("{try_each: {candidates: t_cands, item: t_cand, child: t_use}}", ["t_cands"]),
    (f"{{sequence: [{PROBE}, t_plan, {{try_each: {{candidates: t_cands, item: other, child: t_use}}}}]}}", ["t_cand"]),
    # optional inputs are not checked
    ("t_check", []),
])
def test_written_sets(write, root, missing) -> None:
    assert reads_before_write(write, root) == missing


def test_tree_inputs_count_as_written_and_outputs_must_be_written(write) -> None:
    assert reads_before_write(write, "t_plan", "inputs: [t_target]\n") == []
    path = write(f"tree: t\noutputs: [t_cands]\nroot: {{selector: [{{sequence: [{PROBE}, t_plan]}}, t_script]}}\n")
    assert [p.message for p in validate_file(path)] == ["output 't_cands' is not written on every successful path"]


def test_include_inputs_must_be_written_before_the_include(write) -> None:
    write("tree: sub\ninputs: [t_target]\nroot: t_plan\n", "sub.yaml")
    path = write("tree: t\nroot:\n  sequence: [{include: {tree: sub.yaml, remap: {t_target: probed}}}]\n")
    (problem,) = validate_file(path)
    assert f"{problem.mark}: {problem.message}" == (
        f"{path}:3:15: include 'sequence/sub' reads 'probed' before it is written")
    ok = write("tree: t\nroot:\n  sequence:\n    - t_probe: {label: x, outputs: {target: probed}}\n"
               "    - include: {tree: sub.yaml, remap: {t_target: probed}}\n", "ok.yaml")
    assert validate_file(ok) == []


def test_dollar_dollar_escapes_a_literal(write) -> None:
    root = load_tree(write("tree: t\nroot: {t_probe: {label: $$object}}\n"))
    assert root.decorated.params.label == "$object"


def test_constants_and_list_items_resolve(write) -> None:
    root = load_tree(write("tree: t\nparams:\n  o: {type: str, default: cup}\n"
                           "root: {t_probe: {label: x, offset: $SAFETY_HEIGHT, labels: [$o, fork]}}\n"))
    assert (root.decorated.params.offset, root.decorated.params.labels) == (0.05, ("cup", "fork"))
    root = load_tree(write("tree: t\nroot: {t_probe: {label: x, labels: $CUTLERY_NAMES}}\n", "c.yaml"))
    assert root.decorated.params.labels == ("fork", "knife", "spoon", "cutlery")


def test_validate_needs_no_param_values_but_checks_their_types(write) -> None:
    path = write("tree: t\nparams:\n  n: {type: int, required: true}\n  s: {type: str, required: true}\n"
                 "root: {sequence: [{t_probe: {label: $s, attempts: $n}}, {t_probe: {label: $n}}]}\n")
    assert [p.message for p in validate_file(path)] == ["field 'label' of 't_probe': expected str, got '$n' (an int param)"]
    assert load_spec(path).params["n"].required


def test_a_read_modify_write_port_keeps_its_one_remapped_key(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_probe: {label: x, outputs: {target: p}}\n"
                 "    - t_refine: {inputs: {target: p}}\n    - t_plan: {inputs: {target: p}}\n")
    assert validate_file(path) == []
    root = load_tree(path)
    assert root.decorated.children[1].ports.key_of("target") == root.key("p")
    bad = write("tree: t\nroot: {t_refine: {inputs: {target: a}, outputs: {target: b}}}\n", "bad.yaml")
    assert [p.message for p in validate_file(bad)] == [
        "'t_refine' (input 'target') reads 'a' before it is written",
        "port 'target' of 't_refine' is an input and an output, so it has one key: got 'a' and 'b'"]


@pytest.mark.parametrize("root, dead", [
    ("{sequence: [{force_failure: {child: t_script}}, t_script, t_arm]}", "sequence/t_script"),
    ("{selector: [{force_success: {child: t_script}}, t_arm, t_grip]}", "selector/t_arm"),
    ("{guard: {when: {force_failure: {child: t_check}}, child: t_arm}}", "guard/t_arm"),
])
def test_nodes_that_can_never_run(write, root, dead) -> None:
    path = write(f"tree: t\nroot: {root}\n")
    assert [p.message for p in validate_file(path)] == [f"'{dead}' can never run"]
