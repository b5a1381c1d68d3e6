"""``sequence``: run the children in order until one fails (py_trees' Sequence)."""

from __future__ import annotations

import py_trees

from frida_bt.trees.nodetypes.base import CHILDREN, NODE_TYPES, Keys, NodeType, Rule, in_turn


def flow(analysis, p, s: frozenset[str]) -> tuple[Keys, Keys]:  # noqa: ANN001 - see base.FlowFn
    """Success threads the children's success sets; failure is the meet of where each could fail."""
    return in_turn(analysis, p, s, go_on_success=True)


def build(builder, p, kids):  # noqa: ANN001, ANN201 - see base.BuildFn
    """py_trees' own Sequence."""
    return py_trees.composites.Sequence(p.name, memory=p.settings["memory"], children=kids)


NODE_TYPES.add("sequence", NodeType(
    "sequence", "run the children in order; fail at the first that fails", (CHILDREN,), flow, build,
    fields={"memory": Rule(bool, True)}, classes=(py_trees.composites.Sequence,)))
