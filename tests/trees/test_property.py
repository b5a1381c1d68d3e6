"""Property: any text, and any generated YAML tree document, loads to a TreeRoot or a TreeConfigError.

Nothing else may escape: no YAMLError, KeyError, TypeError or RecursionError;
a tree that loads renders the same twice and ticks without raising.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import py_trees
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from frida_bt.clock import SimClock
from frida_bt.errors import TreeConfigError
from frida_bt.trees import TreeRoot, load_tree, render

TYPES = ["t_script", "t_probe", "t_plan", "t_use", "t_arm", "t_grip", "t_check", "t_prbe", "sequence", "selector",
         "fallback", "parallel", "retry", "repeat", "timeout", "invert", "force_success", "force_failure", "guard",
         "try_each", "include"]
FIELDS = ["name", "doc", "child", "children", "when", "attempts", "count", "seconds", "candidates", "item", "max",
          "budget", "exhausted_code", "label", "mode", "ticks", "eventually", "memory", "policy", "synchronise",
          "inputs", "outputs", "tree", "params", "remap", "bogus"]
SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 12), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=6),
    st.sampled_from(["$object", "$n", "$SAFETY_HEIGHT", "$CUTLERY_NAMES", "$NOPE", "$$x", "S", "F", "R", "top",
                     "t_cands", "t_cand", "t_target", "sub.yaml", "self.yaml", "../x.yaml", "/abs.yaml", "all", "one"]),
)
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=3), st.dictionaries(st.sampled_from(FIELDS), SCALARS, max_size=2))


def _node(children: st.SearchStrategy) -> st.SearchStrategy:
    fields = st.dictionaries(st.sampled_from(FIELDS), st.one_of(VALUES, children, st.lists(children, max_size=3)),
                             max_size=4)
    return st.one_of(
        st.builds(lambda t, kids: {t: kids}, st.sampled_from(TYPES), st.lists(children, max_size=3)),
        st.builds(lambda t, f: {t: f}, st.sampled_from(TYPES), fields),
    )


NODES = st.recursive(
    st.one_of(st.sampled_from(TYPES), st.builds(lambda t, f: {t: f}, st.sampled_from(TYPES),
                                                st.dictionaries(st.sampled_from(FIELDS), VALUES, max_size=3))),
    _node, max_leaves=12,
)
PARAMS = st.dictionaries(
    st.sampled_from(["object", "n", "Bad", "x"]),
    st.fixed_dictionaries({"type": st.sampled_from(["str", "int", "float", "bool", "list[str]", "nope"])},
                          optional={"default": SCALARS, "required": st.booleans(), "min": SCALARS}),
    max_size=3,
)
WELL_LEAVES = st.one_of(
    st.sampled_from(["t_script", "t_check", "t_arm", {"t_probe": {"label": "$object"}}]),
    st.builds(lambda ticks, ev: {"t_script": {"ticks": ticks, "eventually": ev}},
              st.lists(st.sampled_from("SFR"), max_size=4), st.sampled_from("SFR")),
)


def _well(children: st.SearchStrategy) -> st.SearchStrategy:
    kids = st.lists(children, min_size=1, max_size=3)
    return st.one_of(
        st.builds(lambda t, k, m: {t: {"memory": m, "children": k}}, st.sampled_from(["sequence", "selector"]), kids,
                  st.booleans()),
        st.builds(lambda k, p: {"parallel": {"policy": p, "children": k}}, kids, st.sampled_from(["all", "one"])),
        st.builds(lambda c, a: {"retry": {"attempts": a, "child": c}}, children, st.sampled_from([1, 2, "$n"])),
        st.builds(lambda c, a: {"repeat": {"count": a, "child": c}}, children, st.sampled_from([1, 2, "$n"])),
        st.builds(lambda c, x: {"timeout": {"seconds": x, "child": c}}, children, st.sampled_from([0.5, 1, 2.0])),
        st.builds(lambda t, c: {t: {"child": c}}, st.sampled_from(["invert", "force_success", "force_failure"]),
                  children),
        st.builds(lambda w, c: {"guard": {"when": w, "child": c}}, WELL_LEAVES, children),
        st.builds(lambda c, m, b: {"sequence": [{"t_probe": {"label": "x"}}, "t_plan", {"try_each": {
            "candidates": "t_cands", "item": "t_cand", "max": m, "budget": b, "child": c}}]},
                  st.just({"t_use": {"ticks": ["F", "R"]}}), st.sampled_from([1, 3, None]), st.sampled_from([0.7, None])),
        st.just({"include": {"tree": "sub.yaml", "params": {"object": "$object"}}}),
    )


WELL_NODES = st.recursive(WELL_LEAVES, _well, max_leaves=10)
WELL_DOCS = st.fixed_dictionaries(
    {"tree": st.just("t"), "root": st.one_of(WELL_NODES, NODES),
     "params": st.just({"object": {"type": "str", "default": "cup"}, "n": {"type": "int", "default": 2, "min": 1}})},
    optional={"outputs": st.lists(st.sampled_from(["t_target"]), max_size=1)},
)
DOCS = st.fixed_dictionaries(
    {"tree": st.sampled_from(["t", "x-y", 3]), "root": st.one_of(NODES, st.lists(NODES, max_size=2))},
    optional={"params": PARAMS, "inputs": st.lists(st.sampled_from(["t_target", "t_cands", "9"]), max_size=2),
              "outputs": st.lists(st.sampled_from(["t_target", "t_cand"]), max_size=2), "descripton": SCALARS},
)
CALL_PARAMS = st.one_of(st.none(), st.dictionaries(st.sampled_from(["object", "n", "zzz"]), SCALARS, max_size=2))
PROPERTY = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def load_and_tick(text: str, params: dict | None) -> None:
    """Write ``text`` (plus an includable sub.yaml) and check the load's outcome."""
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "sub.yaml").write_text("tree: sub\nparams:\n  object: {type: str, default: cup}\n"
                                    "root: {t_probe: {label: $object}}\n")
        (d / "self.yaml").write_text(text)
        try:
            root = load_tree(d / "self.yaml", params)
        except TreeConfigError as e:
            assert e.problems, "a TreeConfigError always lists its problems"
            assert all(p.mark.file.startswith(tmp) for p in e.problems)
            return
        assert isinstance(root, TreeRoot)
        again = load_tree(d / "self.yaml", params)
        for fmt in ("unicode", "mermaid"):
            assert render(root, fmt) == render(again, fmt), "renders are deterministic"
        tree = py_trees.trees.BehaviourTree(root)
        clock = SimClock()
        tree.setup(clock=clock)
        for _ in range(3):
            tree.tick()
            clock.advance(0.5)
        tree.interrupt()
        py_trees.blackboard.Blackboard.clear()


@PROPERTY
@given(st.text(max_size=200))
def test_any_text_loads_or_reports(text: str) -> None:
    load_and_tick(text, None)


@PROPERTY
@given(DOCS, CALL_PARAMS)
def test_any_generated_document_loads_or_reports(doc: dict, params: dict | None) -> None:
    load_and_tick(yaml.safe_dump(doc, allow_unicode=True), params)


@PROPERTY
@given(WELL_DOCS, CALL_PARAMS)
def test_generated_well_formed_trees_load_or_report(doc: dict, params: dict | None) -> None:
    load_and_tick(yaml.safe_dump(doc), params)


@PROPERTY
@given(st.one_of(DOCS, WELL_DOCS))
def test_generated_documents_in_flow_style(doc: dict) -> None:
    load_and_tick(yaml.safe_dump(doc, default_flow_style=True), {"object": "cup"})


def test_deeply_nested_document_is_a_problem_not_a_crash() -> None:
    deep = "tree: t\nroot: " + "[" * 5000 + "]" * 5000 + "\n"
    load_and_tick(deep, None)
    nested = "tree: t\nroot:\n" + "".join("  " * (i + 1) + "invert:\n" + "  " * (i + 2) + "child:\n"
                                          for i in range(300)) + "  " * 302 + "t_script\n"
    load_and_tick(nested, None)


@pytest.mark.slow
@settings(PROPERTY, max_examples=10_000)
@given(st.one_of(DOCS, WELL_DOCS), CALL_PARAMS, st.booleans())
def test_ten_thousand_generated_documents_and_param_sets_load_or_report(doc: dict, params: dict | None,
                                                                         flow: bool) -> None:
    load_and_tick(yaml.safe_dump(doc, allow_unicode=True, default_flow_style=flow), params)
