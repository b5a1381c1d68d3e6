"""Plan -> py_trees: plain py_trees nodes wherever they are right.

Each structural node is built by its node type (:mod:`frida_bt.trees.nodetypes`):
composites, retry, repeat, invert and force_* as py_trees' own classes, so a
built tree ticks as fast as the same tree written in Python; timeout (on the
injected clock), try_each, guard and if are frida's.  Leaves are built as
``cls(name, params, namespace=..., wiring={port: key})``.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import py_trees

from frida_bt.blackboard.keys import Key
from frida_bt.errors import Problem, TreeConfigError
from frida_bt.trees.dataflow import key_types
from frida_bt.trees.loader import load_spec_problems
from frida_bt.trees.nodetypes import NODE_TYPES
from frida_bt.trees.plan import PlanNode
from frida_bt.trees.root import TreeRoot
from frida_bt.trees.spec import TreeSpec
from frida_bt.trees.validate import check_spec, sort_problems, unique

Behaviour = py_trees.behaviour.Behaviour
_runs = itertools.count(1)


def new_namespace(tree: str) -> str:
    """Return a fresh run namespace ``/frida/<tree>_<n>`` (n counts per process)."""
    return f"/frida/{tree}_{next(_runs)}"


class Builder:
    """Instantiates a plan under one run namespace."""

    def __init__(self, namespace: str, types: Mapping[str, Key[Any]]) -> None:
        """Keys are created under ``namespace``; ``types`` gives each run-level key its Key."""
        self.namespace = namespace
        self.types = types
        self.problems: list[Problem] = []

    def build(self, p: PlanNode) -> Behaviour:
        """Return the py_trees node of plan node ``p`` and its subtree (its node type builds it)."""
        node: Behaviour = self._leaf(p) if p.cls is not None else NODE_TYPES.get(p.type).build(self, p, [
            self.build(c) for c in p.children])
        if p.included:  # what render --collapse-includes draws it as (read back with getattr)
            node.frida_included = p.included  # type: ignore[attr-defined]  # an attribute py_trees does not declare
        return node

    def key(self, name: str, *, many: bool) -> Key[Any]:
        """Return the Key of run-level key ``name`` (for a node type that reads or writes keys itself)."""
        # A key no port declares still gets a Key so writes go through PortAccess.
        return self.types.get(name) or Key(name, object, many=many)

    def _leaf(self, p: PlanNode) -> Behaviour:
        assert p.cls is not None
        try:
            return p.cls(p.name, p.params, namespace=self.namespace, wiring=dict(p.wiring))
        except Exception as e:  # noqa: BLE001 - a leaf that cannot be built is a problem of the file
            self.problems.append(Problem(p.spec.mark, f"behaviour '{p.type}' could not be built: "
                                                      f"{type(e).__name__}: {e}"))
            return py_trees.behaviours.Failure(p.name)


def build_tree(spec: TreeSpec, params: Mapping[str, Any] | None = None, *, namespace: str | None = None) -> TreeRoot:
    """Check ``spec`` with ``params`` and build it; TreeConfigError with every problem."""
    plan, problems = check_spec(spec, params, require=True)
    if problems or plan is None:
        raise TreeConfigError(sort_problems(problems))
    types = key_types(plan)
    builder = Builder(namespace or new_namespace(spec.name), types)
    root = builder.build(plan)
    if builder.problems:
        raise TreeConfigError(sort_problems(builder.problems))
    return TreeRoot(root, spec, builder.namespace, types)


def load_tree(path: Path | str, params: Mapping[str, Any] | None = None, *, search_path: Sequence[Path | str] = (),
              namespace: str | None = None) -> TreeRoot:
    """Load, validate and build the tree file at ``path``; TreeConfigError lists every problem."""
    spec, problems = load_spec_problems(path, search_path)
    if spec is not None and not problems:
        return build_tree(spec, params, namespace=namespace)
    if spec is not None:
        problems += check_spec(spec, params, require=True, flow=False)[1]
    raise TreeConfigError(sort_problems(unique(problems)))


def load_spec(path: Path | str, *, search_path: Sequence[Path | str] = ()) -> TreeSpec:
    """Load a tree file's spec (shape, names, includes); TreeConfigError on problems."""
    spec, problems = load_spec_problems(path, search_path)
    if problems or spec is None:
        raise TreeConfigError(sort_problems(problems))
    return spec
