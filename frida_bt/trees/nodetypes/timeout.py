"""``timeout``: fail with TIMEOUT when the child runs longer than ``seconds`` on the run's clock."""

from __future__ import annotations

from typing import Any

from frida_bt.trees.decorators import ClockTimeout
from frida_bt.trees.nodetypes.base import LF, NODE_TYPES, Keys, NodeType, Rule, meet


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """The child's outcomes; it may also fail on its own, having written only last_failure."""
    ok, fail = analysis.run(p.children[0], s)
    return ok, meet(fail, s | {LF})


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """Frida's ClockTimeout (py_trees' reads the wall clock)."""
    return ClockTimeout(p.name, kids[0], p.settings["seconds"], namespace=builder.namespace)


NODE_TYPES.add("timeout", NodeType(
    "timeout", "fail with TIMEOUT when the child runs longer than 'seconds' of the run's clock", ("child",),
    flow, build, fields={"seconds": Rule(float, positive=True)}, classes=(ClockTimeout,),
    label=lambda node: f"timeout {node.seconds:g} s"))
