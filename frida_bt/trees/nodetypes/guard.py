"""``guard``: tick ``when`` every tick first; run ``child`` only while it succeeds (frida's Guard)."""

from __future__ import annotations

from typing import Any

from frida_bt.trees.decorators import Guard
from frida_bt.trees.nodetypes.base import LF, NODE_TYPES, Keys, NodeType, meet


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """The child starts from what ``when`` wrote on success; a failing ``when`` records a failure."""
    when_ok, when_fail = analysis.run(p.children[0], s)
    ok, fail = analysis.run(p.children[1], when_ok)
    return ok, meet(None if when_fail is None else when_fail | {LF}, fail)


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """Frida's Guard composite."""
    return Guard(p.name, kids[0], kids[1], namespace=builder.namespace)


NODE_TYPES.add("guard", NodeType(
    "guard", "tick 'when' every tick; run 'child' while it succeeds, stop it (and fail) when it fails",
    ("when", "child"), flow, build, classes=(Guard,)))
