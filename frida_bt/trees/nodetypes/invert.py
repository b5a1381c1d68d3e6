"""``invert``: swap the child's success and failure (py_trees' Inverter)."""

from __future__ import annotations

from typing import Any

import py_trees

from frida_bt.trees.nodetypes.base import NODE_TYPES, Keys, NodeType


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """The child's sets, swapped."""
    ok, fail = analysis.run(p.children[0], s)
    return fail, ok


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """py_trees' own Inverter."""
    return py_trees.decorators.Inverter(p.name, kids[0])


NODE_TYPES.add("invert", NodeType("invert", "swap the child's success and failure", ("child",), flow, build,
                                  classes=(py_trees.decorators.Inverter,)))
