"""``include: {..., inherit: true}``: params the including file also declares are passed on, not copied."""

from __future__ import annotations

from frida_bt.trees import load_spec, validate_file
from frida_bt.trees.plan import Planner
from frida_bt.trees.scope import bind_params

SUB = "tree: sub\nparams:\n  label: {type: str, required: true}\n  attempts: {type: int, default: 1}\n" \
      "root:\n  t_probe: {label: $label, attempts: $attempts}\n"


def _leaf_params(path, params):
    spec = load_spec(path)
    values, problems = bind_params(spec, params, require=True)
    plan = Planner(require=True).tree(spec, values)
    assert not problems
    return next(p.params for p in plan.walk() if p.cls is not None)


def test_inherit_binds_the_shared_params(write) -> None:
    write(SUB, "sub.yaml")
    top = write("tree: t\nparams:\n  label: {type: str, required: true}\n  attempts: {type: int, default: 3}\n"
                "root:\n  include: {tree: sub.yaml, inherit: true}\n")
    assert validate_file(top) == []
    params = _leaf_params(top, {"label": "cup"})
    assert (params.label, params.attempts) == ("cup", 3)


def test_an_explicit_binding_wins_over_inherit(write) -> None:
    write(SUB, "sub.yaml")
    top = write("tree: t\nparams:\n  label: {type: str, required: true}\n  attempts: {type: int, default: 3}\n"
                "root:\n  include: {tree: sub.yaml, inherit: true, params: {attempts: 2}}\n")
    assert _leaf_params(top, {"label": "cup"}).attempts == 2


def test_without_inherit_a_required_param_must_be_bound(write) -> None:
    sub = write(SUB, "sub.yaml")
    top = write("tree: t\nparams:\n  label: {type: str, required: true}\nroot:\n  include: {tree: sub.yaml}\n")
    assert [p.message for p in validate_file(top)] == [f"include of '{sub}' does not bind its required param 'label'"]


def test_inherit_must_be_a_bool(write) -> None:
    write(SUB, "sub.yaml")
    top = write("tree: t\nparams:\n  label: {type: str, required: true}\n"
                "root:\n  include: {tree: sub.yaml, inherit: yes please, params: {label: $label}}\n")
    (p,) = validate_file(top)
    assert (p.mark.line, p.message) == (5, "'inherit' of 'include' must be true or false, got 'yes please'")
