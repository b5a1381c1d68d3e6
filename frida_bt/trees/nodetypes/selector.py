"""``selector`` (also ``fallback``): try the children in order until one succeeds (py_trees' Selector)."""

from __future__ import annotations

from typing import Any

import py_trees

from frida_bt.trees.nodetypes.base import CHILDREN, NODE_TYPES, Keys, NodeType, Rule, in_turn


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """Failure threads the children's failure sets; success is the meet of where each could succeed."""
    return in_turn(analysis, p, s, go_on_success=False)


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """py_trees' own Selector."""
    return py_trees.composites.Selector(p.name, memory=p.settings["memory"], children=kids)


for _name in ("selector", "fallback"):
    NODE_TYPES.add(_name, NodeType(
        _name, "try the children in order; succeed at the first that succeeds", (CHILDREN,), flow, build,
        fields={"memory": Rule(bool, True)}, classes=(py_trees.composites.Selector,)))
