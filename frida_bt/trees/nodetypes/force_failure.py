"""``force_failure``: a success of the child is a failure (py_trees' SuccessIsFailure)."""

from __future__ import annotations

from typing import Any

import py_trees

from frida_bt.trees.nodetypes.base import NODE_TYPES, Keys, NodeType, meet


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """Fails with what both outcomes wrote; never succeeds."""
    ok, fail = analysis.run(p.children[0], s)
    return None, meet(ok, fail)


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """py_trees' own SuccessIsFailure."""
    return py_trees.decorators.SuccessIsFailure(p.name, kids[0])


NODE_TYPES.add("force_failure", NodeType("force_failure", "success -> failure", ("child",), flow, build,
                                         classes=(py_trees.decorators.SuccessIsFailure,)))
