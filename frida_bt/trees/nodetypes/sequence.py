"""``sequence``: run the children in order until one fails (py_trees' Sequence)."""

from __future__ import annotations

from typing import Any

import py_trees

from frida_bt.trees.nodetypes.base import CHILDREN, NODE_TYPES, Keys, NodeType, Rule, in_turn


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """Success threads the children's success sets; failure is the meet of where each could fail."""
    return in_turn(analysis, p, s, go_on_success=True)


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """py_trees' own Sequence."""
    return py_trees.composites.Sequence(p.name, memory=p.settings["memory"], children=kids)


NODE_TYPES.add("sequence", NodeType(
    "sequence", "run the children in order; fail at the first that fails", (CHILDREN,), flow, build,
    fields={"memory": Rule(bool, True)}, classes=(py_trees.composites.Sequence,)))
