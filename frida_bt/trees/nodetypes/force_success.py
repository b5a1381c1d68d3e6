"""``force_success``: a failure of the child is a success (py_trees' FailureIsSuccess)."""

from __future__ import annotations

from typing import Any

import py_trees

from frida_bt.trees.nodetypes.base import NODE_TYPES, Keys, NodeType, meet


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """Succeeds with what both outcomes wrote; never fails."""
    ok, fail = analysis.run(p.children[0], s)
    return meet(ok, fail), None


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """py_trees' own FailureIsSuccess."""
    return py_trees.decorators.FailureIsSuccess(p.name, kids[0])


NODE_TYPES.add("force_success", NodeType("force_success", "failure -> success", ("child",), flow, build,
                                         classes=(py_trees.decorators.FailureIsSuccess,)))
