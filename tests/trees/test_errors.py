"""One test per class of tree-file error: exact place (file:line:col) and message."""

from __future__ import annotations

import os

import pytest

from frida_bt.errors import TreeConfigError
from frida_bt.trees import load_tree, validate_file


def at(path, line: int, token: str) -> str:
    """Return 'file:line:col' of the first ``token`` on 1-based ``line`` of the file."""
    text = path.read_text().splitlines()[line - 1]
    return f"{path}:{line}:{text.index(token) + 1}"


def problems(path, **kwargs) -> list[str]:
    """The problems of a file as printed, without hints."""
    return [f"{p.mark}: {p.message}" for p in validate_file(path, **kwargs)]


def test_misspelt_behaviour_names_place_and_guess(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_prbe: {label: x}\n")
    assert problems(path) == [f"{path}:4:7: unknown behaviour 't_prbe' (did you mean 't_probe'?)"]
    (problem,) = validate_file(path)
    assert "t_probe" in problem.hint and "sequence" in problem.hint


def test_bare_string_misspelt_behaviour(write) -> None:
    path = write("tree: t\nroot:\n  sequence: [t_scirpt]\n")
    assert problems(path) == [f"{path}:3:14: unknown behaviour 't_scirpt' (did you mean 't_script'?)"]


def test_unknown_leaf_field(write) -> None:
    path = write("tree: t\nroot:\n  t_probe:\n    label: x\n    atempts: 2\n")
    assert problems(path) == [f"{path}:5:5: unknown field 'atempts' of 't_probe' (did you mean 'attempts'?)"]
    assert "attempts: int" in validate_file(path)[0].hint


def test_unknown_decorator_field(write) -> None:
    path = write("tree: t\nroot:\n  retry:\n    atempts: 2\n    child: t_script\n")
    assert problems(path) == [
        f"{path}:3:3: 'retry' is missing required field 'attempts'",
        f"{path}:4:5: unknown field 'atempts' of 'retry' (did you mean 'attempts'?)",
    ]


def test_missing_required_param(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_probe: {attempts: 2}\n")
    assert problems(path) == [f"{path}:4:7: 't_probe' is missing required field 'label'"]


def test_wrong_param_type(write) -> None:
    path = write("tree: t\nroot:\n  t_probe: {label: x, attempts: two}\n")
    assert problems(path) == [f"{at(path, 3, 'two')}: field 'attempts' of 't_probe': expected int, got string 'two'"]


def test_list_of_wrong_items(write) -> None:
    path = write("tree: t\nroot:\n  t_probe: {label: x, labels: [a, 3]}\n")
    assert problems(path) == [f"{at(path, 3, '3')}: field 'labels' of 't_probe': expected str, got int 3"]


def test_out_of_range_list_item_points_at_the_item(write) -> None:
    path = write("tree: t\nroot:\n  t_probe:\n    label: x\n    weights:\n      - 0.5\n      - -1\n")
    assert problems(path) == [f"{path}:7:9: field 'weights' of 't_probe': -1.0 is below the minimum 0"]


def test_out_of_range_and_not_in_choices(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_probe: {label: x, attempts: 9}\n"
                 "    - t_probe: {label: x, mode: diagonal}\n")
    assert problems(path) == [
        f"{at(path, 4, '9')}: field 'attempts' of 't_probe': 9 is above the maximum 5",
        f"{at(path, 5, 'diagonal')}: field 'mode' of 't_probe': 'diagonal' is not one of 'top', 'side'",
    ]


def test_param_ref_type_is_checked_against_the_field(write) -> None:
    path = write("tree: t\nparams:\n  n: {type: str, default: a}\nroot:\n  t_probe: {label: x, attempts: $n}\n")
    assert problems(path) == [f"{at(path, 5, '$n')}: field 'attempts' of 't_probe': expected int, got string 'a'"]


def test_unknown_param_ref_and_constant(write) -> None:
    path = write("tree: t\nparams:\n  object: {type: str, required: true}\nroot:\n  sequence:\n"
                 "    - t_probe: {label: $objct}\n    - t_probe: {label: x, offset: $SAFTY_HEIGHT}\n")
    assert problems(path) == [
        f"{at(path, 6, '$objct')}: unknown param '$objct' (did you mean '$object'?)",
        f"{at(path, 7, '$SAFTY')}: unknown constant '$SAFTY_HEIGHT' (did you mean '$SAFETY_HEIGHT'?)",
    ]
    assert "object: str (required)" in validate_file(path)[0].hint


def test_read_before_write(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    name: s\n    children:\n      - t_plan\n      - t_probe: {label: x}\n")
    (problem,) = validate_file(path)
    assert f"{problem.mark}: {problem.message}" == f"{path}:6:9: 's/t_plan' (input 'target') reads 't_target' before it is written"
    assert problem.hint == "written by s/t_probe, but not on every path before this node"


def test_read_before_write_on_one_branch_of_a_selector(write) -> None:
    path = write(
        "tree: t\nroot:\n  sequence:\n    name: s\n    children:\n"
        "      - selector: [t_probe: {label: x}, t_script]\n"
        "      - t_plan\n"
    )
    assert problems(path) == [f"{path}:7:9: 's/t_plan' (input 'target') reads 't_target' before it is written"]


def test_written_on_every_branch_and_inputs_count_as_written(write) -> None:
    both = write("tree: t\nroot:\n  sequence:\n    - selector: [t_probe: {label: x}, t_probe: {label: y}]\n    - t_plan\n")
    given = write("tree: t\ninputs: [t_target]\nroot: t_plan\n", "given.yaml")
    assert problems(both) == [] and problems(given) == []


def test_remapped_input_reads_the_remapped_key(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_probe: {label: x}\n"
                 "    - t_plan: {inputs: {target: elsewhere}}\n")
    assert problems(path) == [f"{at(path, 5, 'elsewhere')}: 'sequence/t_plan' (input 'target') reads 'elsewhere' before it is written"]


def test_key_type_conflict(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_probe: {label: x}\n"
                 "    - t_other: {outputs: {out: t_target}}\n")
    (problem,) = validate_file(path)
    assert f"{problem.mark}: {problem.message}" == (
        f"{at(path, 5, 't_target')}: key 't_target' is used as str by output 'out' of 'sequence/t_other' "
        f"but as Point by output 'target' of 'sequence/t_probe' at {path}:4:7")


def test_try_each_candidates_must_be_a_tuple_of_the_item_type(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_probe: {label: x}\n    - t_other\n"
                 "    - try_each: {candidates: t_target, item: t_cand, child: t_use}\n"
                 "    - t_plan\n"
                 "    - try_each: {candidates: t_cands, item: t_other, child: t_script}\n")
    assert problems(path) == [
        f"{at(path, 6, 't_target')}: try_each candidates 't_target' holds one Point, not a tuple of candidates",
        f"{at(path, 8, 't_other')}: try_each item 't_other' holds str but candidates 't_cands' holds tuple[Point, ...]",
    ]


def test_parallel_resource_conflict(write) -> None:
    path = write("tree: t\nroot:\n  parallel:\n    name: both\n    children:\n      - t_arm\n      - t_grip\n"
                 "      - sequence: [t_script, t_arm]\n")
    assert problems(path) == [f"{path}:8:9: parallel branches 't_arm' and 'sequence' of 'both' both command the arm"]


def test_include_escape_absolute_and_dotdot(write, tmp_path) -> None:
    write("tree: o\nroot: t_script\n", "outside.yaml")
    path = write(f"tree: t\nroot:\n  sequence:\n    - include: {{tree: ../outside.yaml}}\n"
                 f"    - include: {{tree: {tmp_path / 'outside.yaml'}}}\n", "sub/t.yaml")
    assert problems(path) == [
        f"{at(path, 4, '../')}: include path '../outside.yaml' leaves the tree search path ('..')",
        f"{at(path, 5, str(tmp_path))}: include path '{tmp_path / 'outside.yaml'}' is absolute",
    ]


@pytest.mark.skipif(not hasattr(os, "symlink"), reason="needs symlinks")
def test_include_symlink_escape(write, tmp_path) -> None:
    write("tree: o\nroot: t_script\n", "outside.yaml")
    path = write("tree: t\nroot:\n  include: {tree: link.yaml}\n", "sub/t.yaml")
    os.symlink(tmp_path / "outside.yaml", tmp_path / "sub" / "link.yaml")
    assert problems(path) == [f"{path}:3:19: include 'link.yaml' resolves outside the tree search path "
                              f"(a symlink to outside.yaml)"]


def test_include_not_found_lists_the_search_path(write, tmp_path) -> None:
    path = write("tree: t\nroot:\n  include: {tree: nope.yaml}\n")
    (problem,) = validate_file(path, search_path=[tmp_path / "extra"])
    assert f"{problem.mark}: {problem.message}" == f"{path}:3:19: included tree 'nope.yaml' not found"
    assert problem.hint == f"searched: {tmp_path}, {tmp_path / 'extra'}"


def test_include_cycle_reports_the_chain(write, tmp_path) -> None:
    a = write("tree: a\nroot:\n  include: {tree: b.yaml}\n", "a.yaml")
    b = write("tree: b\nroot:\n  sequence:\n    - t_script\n    - include: {tree: a.yaml}\n", "b.yaml")
    assert problems(a) == [f"{at(b, 5, 'a.yaml')}: include cycle: {a} -> {b} -> {a}"]


def test_duplicate_explicit_name(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_script: {name: go}\n"
                 "    - retry: {attempts: 2, child: {t_script: {name: go}}}\n")
    assert problems(path) == [f"{at(path, 5, 'go')}: duplicate node name 'go' (first at {at(path, 4, 'go')})"]


def test_yaml_syntax_error(write) -> None:
    path = write("tree: t\nroot:\n  sequence: [t_script, \n  - oops\n")
    (problem,) = validate_file(path)
    assert str(problem.mark) == f"{path}:4:3"
    assert problem.message.startswith("YAML syntax error: ")


@pytest.mark.parametrize("text, col, tag", [
    ("root: !!python/object/apply:os.system [ls]\n", 7, "tag:yaml.org,2002:python/object/apply:os.system"),
    ("root: !custom t_script\n", 7, "!custom"),
    ("root: !!str t_script\n", 7, "tag:yaml.org,2002:str"),
])
def test_tags_are_rejected(write, text, col, tag) -> None:
    path = write("tree: t\n" + text)
    assert problems(path) == [f"{path}:2:{col}: YAML tags are not allowed ('{tag}')"]


def test_anchors_and_aliases_are_rejected(write) -> None:
    path = write("tree: t\nroot:\n  sequence: &s [t_script]\n")
    assert problems(path) == [f"{path}:3:13: YAML anchors are not allowed ('&s')"]


def test_node_shape_errors(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_script: {}\n      name: x\n    - retry: {attempts: 2}\n"
                 "    - 42\n")
    assert problems(path) == [
        f"{path}:4:7: a node is a mapping with exactly one key (its type); found 2: t_script, name",
        f"{path}:6:7: 'retry' needs a 'child:' node",
        f"{path}:7:7: expected a node (a behaviour name or a one-key mapping), got 42",
    ]


def test_header_errors(write) -> None:
    path = write("tree: t\ndescripton: x\nparams:\n  n: {type: integer}\n  k: {type: int, default: 0, min: 1}\n"
                 "  Big: {type: str}\nroot: t_script\n")
    assert problems(path) == [
        f"{path}:2:1: unknown tree file key 'descripton' (did you mean 'description'?)",
        f"{at(path, 4, 'integer')}: param 'n': unknown param type 'integer'; use one of str, int, float, bool, list[str], list[float]",
        f"{at(path, 5, '0')}: param 'k': default 0 is below the minimum 1",
        f"{path}:6:3: param name 'Big' must be a lower-case identifier",
    ]


def test_all_problems_at_once_from_load_tree(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_prbe\n    - t_probe: {label: 3}\n    - t_plan\n")
    with pytest.raises(TreeConfigError) as info:
        load_tree(path)
    assert [f"{p.mark}: {p.message}" for p in info.value.problems] == [
        f"{path}:4:7: unknown behaviour 't_prbe' (did you mean 't_probe'?)",
        f"{at(path, 5, '3')}: field 'label' of 't_probe': expected str, got int 3",
    ]
    assert str(info.value).startswith(f"{path}:4:7: unknown behaviour 't_prbe'")


def test_include_param_binding_errors(write) -> None:
    write("tree: sub\nparams:\n  object: {type: str, required: true}\n  n: {type: int, default: 1}\n"
          "root: {t_probe: {label: $object, attempts: $n}}\n", "sub.yaml")
    path = write("tree: t\nroot:\n  sequence:\n    - include: {tree: sub.yaml, params: {n: 2}}\n"
                 "    - include: {tree: sub.yaml, params: {object: x, n: many, objct: y}}\n")
    sub = path.parent / "sub.yaml"
    assert problems(path) == [
        f"{path}:4:7: include of '{sub}' does not bind its required param 'object'",
        f"{at(path, 5, 'many')}: param 'n' of '{sub}': expected int, got string 'many'",
        f"{at(path, 5, 'objct')}: unknown param 'objct' of '{sub}' (did you mean 'object'?)",
    ]


def test_a_bad_field_does_not_hide_dataflow_problems(write) -> None:
    path = write("tree: t\nroot:\n  sequence:\n    - t_probe: {label: x, attempts: 0}\n    - t_use\n"
                 "    - t_prbe: {label: $nope}\n")
    assert problems(path) == [
        f"{at(path, 4, '0')}: field 'attempts' of 't_probe': 0 is below the minimum 1",
        f"{at(path, 6, 't_prbe')}: unknown behaviour 't_prbe' (did you mean 't_probe'?)",
        f"{at(path, 6, '$nope')}: unknown param '$nope'",
    ]  # an unknown behaviour might write anything: no dataflow verdicts then
    path = write("tree: t\nroot:\n  sequence:\n    - t_probe: {label: x, attempts: 0}\n    - t_use\n", "b.yaml")
    assert problems(path) == [
        f"{at(path, 4, '0')}: field 'attempts' of 't_probe': 0 is below the minimum 1",
        f"{at(path, 5, 't_use')}: 'sequence/t_use' (input 'cand') reads 't_cand' before it is written",
    ]


def test_params_rejected_by_their_own_check(write) -> None:
    path = write("tree: t\nroot: {t_script: {ticks: [S, X]}}\n")
    assert problems(path) == [f"{path}:2:8: params of 't_script' rejected: ticks must be S, F or R, got ['X']"]


def test_errors_cross_a_process_boundary_intact() -> None:
    import pickle

    from frida_bt.errors import BackendError, Problem, SourceMark, TreeConfigError
    from frida_bt.types import Code, FailureKind

    tree_error = TreeConfigError([Problem(SourceMark("t.yaml", 3, 5), "unknown node 'sequnce'", "did you mean")])
    back = pickle.loads(pickle.dumps(tree_error))  # a bench worker's error reaches the parent
    assert str(back) == str(tree_error)
    assert back.problems[0].mark == SourceMark("t.yaml", 3, 5)
    backend_error = BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER, "nothing near the point")
    assert pickle.loads(pickle.dumps(backend_error)).failure == backend_error.failure


def test_a_comma_in_a_flow_style_doc_gets_a_quoting_hint(write) -> None:
    path = write("tree: t\nparams:\n  hand: {type: float, default: 0.1, doc: offset, m}\nroot: t_script\n")
    (p,) = validate_file(path)
    assert f"{p.mark}: {p.message}" == f"{path}:3:{text_col(path, 3, 'm}')}: unknown field 'm' of param 'hand'"
    assert p.hint == 'a comma ends a value in {...}: quote a doc that holds one, doc: "..., m"'


def text_col(path, line: int, token: str) -> int:
    return path.read_text().splitlines()[line - 1].index(token) + 1
