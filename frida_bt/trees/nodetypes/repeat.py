"""``repeat``: run the child ``count`` times while it succeeds (py_trees' Repeat)."""

from __future__ import annotations

from typing import Any

import py_trees

from frida_bt.trees.nodetypes.base import NODE_TYPES, NodeType, Rule, pass_through


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """py_trees' own Repeat."""
    return py_trees.decorators.Repeat(p.name, kids[0], num_success=p.settings["count"])


NODE_TYPES.add("repeat", NodeType(
    "repeat", "run the child 'count' times while it succeeds", ("child",), pass_through, build,
    fields={"count": Rule(int, min=1)}, classes=(py_trees.decorators.Repeat,),
    label=lambda node: f"repeat ×{node.num_success}"))
