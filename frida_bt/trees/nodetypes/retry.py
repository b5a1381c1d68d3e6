"""``retry``: run the child again after a failure, up to ``attempts`` times (py_trees' Retry)."""

from __future__ import annotations

from typing import Any

import py_trees

from frida_bt.trees.nodetypes.base import NODE_TYPES, NodeType, Rule, pass_through


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """py_trees' own Retry."""
    return py_trees.decorators.Retry(p.name, kids[0], num_failures=p.settings["attempts"])


NODE_TYPES.add("retry", NodeType(
    "retry", "run the child again after a failure, at most 'attempts' runs", ("child",), pass_through, build,
    fields={"attempts": Rule(int, min=1)}, classes=(py_trees.decorators.Retry,),
    label=lambda node: f"retry ×{node.num_failures}"))
