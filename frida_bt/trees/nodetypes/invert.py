"""``invert``: swap the child's success and failure (py_trees' Inverter)."""

from __future__ import annotations

import py_trees

from frida_bt.trees.nodetypes.base import NODE_TYPES, Keys, NodeType


def flow(analysis, p, s: frozenset[str]) -> tuple[Keys, Keys]:  # noqa: ANN001 - see base.FlowFn
    """The child's sets, swapped."""
    ok, fail = analysis.run(p.children[0], s)
    return fail, ok


def build(builder, p, kids):  # noqa: ANN001, ANN201 - see base.BuildFn
    """py_trees' own Inverter."""
    return py_trees.decorators.Inverter(p.name, kids[0])


NODE_TYPES.add("invert", NodeType("invert", "swap the child's success and failure", ("child",), flow, build,
                                  classes=(py_trees.decorators.Inverter,)))
