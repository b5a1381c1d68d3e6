"""``selector`` (also ``fallback``): try the children in order until one succeeds (py_trees' Selector)."""

from __future__ import annotations

import py_trees

from frida_bt.trees.nodetypes.base import CHILDREN, NODE_TYPES, Keys, NodeType, Rule, in_turn


def flow(analysis, p, s: frozenset[str]) -> tuple[Keys, Keys]:  # noqa: ANN001 - see base.FlowFn
    """Failure threads the children's failure sets; success is the meet of where each could succeed."""
    return in_turn(analysis, p, s, go_on_success=False)


def build(builder, p, kids):  # noqa: ANN001, ANN201 - see base.BuildFn
    """py_trees' own Selector."""
    return py_trees.composites.Selector(p.name, memory=p.settings["memory"], children=kids)


for _name in ("selector", "fallback"):
    NODE_TYPES.add(_name, NodeType(
        _name, "try the children in order; succeed at the first that succeeds", (CHILDREN,), flow, build,
        fields={"memory": Rule(bool, True)}, classes=(py_trees.composites.Selector,)))
