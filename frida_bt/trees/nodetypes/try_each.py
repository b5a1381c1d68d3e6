"""``try_each``: run the child once per candidate of a blackboard tuple until it succeeds (frida's TryEach)."""

from __future__ import annotations

from typing import Any

from frida_bt.trees.decorators import TryEach
from frida_bt.trees.nodetypes.base import LF, NODE_TYPES, Keys, NodeType, Rule
from frida_bt.types import Code


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """The candidates must be written before; the child also sees the item; failing writes last_failure."""
    if "candidates" in p.keys:
        analysis.require(p.keys["candidates"], s, p.spec.field_mark("candidates"), f"try_each '{p.path}'")
    item = {p.keys["item"]} if "item" in p.keys else set()
    ok, _ = analysis.run(p.children[0], s | item)
    return ok, s | {LF}


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """Frida's TryEach, reading and writing the run-level keys the plan resolved."""
    s = p.settings
    cand, item = p.keys["candidates"], p.keys["item"]
    return TryEach(p.name, kids[0], namespace=builder.namespace,
                   candidates=(cand, builder.key(cand, many=True)), item=(item, builder.key(item, many=False)),
                   max_tries=s["max"], budget=s["budget"], exhausted_code=s["exhausted_code"])


def label(node: Any) -> str:
    """'try_each grasps (max 5, budget 120 s)'."""
    limits = [f"max {node.max_tries}"] if node.max_tries else []
    limits += [f"budget {node.budget:g} s"] if node.budget else []
    text = f"try_each {node.ports.key_of('candidates').rsplit('/', 1)[-1]}"
    return text + (f" ({', '.join(limits)})" if limits else "")


NODE_TYPES.add("try_each", NodeType(
    "try_each", "run the child once per candidate (best first) until it succeeds", ("child",), flow, build,
    fields={
        "candidates": Rule(str),
        "item": Rule(str),
        "max": Rule(int, None, min=1),
        "budget": Rule(float, None, positive=True),
        "exhausted_code": Rule(str, Code.CANDIDATES_EXHAUSTED, refers="code"),
    },
    classes=(TryEach,), label=label))
