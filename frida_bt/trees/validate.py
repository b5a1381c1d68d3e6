"""Validation: every problem of a tree file, before anything runs.

``validate_file`` loads (shape, names, includes), plans (types, fields,
params, ``$refs``) and runs the dataflow checks (read-before-write, key
types, try_each, parallel resources), and returns all problems at once,
sorted by place.  The behaviour classes are imported only to read their
declared ``Params``, ports and resources; nothing is built or set up.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from frida_bt.errors import Problem
from frida_bt.trees.dataflow import check_flow, check_key_types, check_resources, check_try_each, key_types
from frida_bt.trees.loader import load_spec_problems
from frida_bt.trees.plan import PlanNode, Planner
from frida_bt.trees.refs import node_ref_problems
from frida_bt.trees.scope import bind_params
from frida_bt.trees.spec import TreeSpec

_registered = False


def register_behaviours() -> None:
    """Import the behaviour package once so that its leaves are registered."""
    global _registered
    if not _registered:
        importlib.import_module("frida_bt.behaviours")
        _registered = True


def check_spec(tree: TreeSpec, params: Mapping[str, Any] | None = None, *, require: bool = False,
               flow: bool = True) -> tuple[PlanNode | None, list[Problem]]:
    """Plan and check ``tree`` with ``params``; return the plan (None if unplannable) and the problems.

    ``require``: required params must have values (load time); otherwise
    they are checked by type only (validate time).  ``flow``: run the
    dataflow checks too (skipped when loading dropped broken nodes, whose
    writes would be missed).
    """
    register_behaviours()
    values, problems = bind_params(tree, params, require=require)
    planner = Planner(require=require)
    plan = planner.tree(tree, values)
    problems += planner.problems
    if plan is not None and flow and planner.complete:
        problems += node_ref_problems(planner.node_refs, {p.name for p in plan.walk()})
        problems += check_flow(tree, plan)
        problems += check_key_types(plan)
        problems += check_try_each(plan, key_types(plan))
        problems += check_resources(plan)
    return plan, unique(problems)


def validate_file(path: Path | str, *, search_path: Sequence[Path | str] = ()) -> list[Problem]:
    """Return every problem of the tree file at ``path`` (empty when it is valid)."""
    spec, problems = load_spec_problems(path, search_path)
    if spec is not None:
        problems += check_spec(spec, flow=not problems)[1]
    return sort_problems(unique(problems))


def sort_problems(problems: list[Problem]) -> list[Problem]:
    """Return problems in file, line, column order (as TreeConfigError prints them)."""
    return sorted(problems, key=lambda p: (p.mark.file, p.mark.line, p.mark.column))


def unique(problems: list[Problem]) -> list[Problem]:
    # A file included twice is checked twice; report each problem once.
    seen, out = set(), []
    for p in problems:
        if p not in seen:
            seen.add(p)
            out.append(p)
    return out
