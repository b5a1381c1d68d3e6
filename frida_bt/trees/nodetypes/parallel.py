"""``parallel``: tick every child each tick; succeed when all (or one) succeeded (py_trees' Parallel)."""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import ParallelPolicy

from frida_bt.trees.nodetypes.base import CHILDREN, NODE_TYPES, Keys, NodeType, Rule, meet, union


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """Every child starts from the same set; with policy all, success is their union."""
    outs = [analysis.run(c, s) for c in p.children]
    ok: Keys = None
    fail: Keys = None
    for i, (o, f) in enumerate(outs):
        fail = meet(fail, f)
        if p.settings.get("policy") == "one":
            ok = meet(ok, o)
        else:
            ok = o if i == 0 else union(ok, o)
    return ok if outs else s, fail


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """py_trees' own Parallel with SuccessOnAll or SuccessOnOne."""
    s = p.settings
    policy = (ParallelPolicy.SuccessOnOne() if s["policy"] == "one"
              else ParallelPolicy.SuccessOnAll(synchronise=s["synchronise"]))
    return py_trees.composites.Parallel(p.name, policy=policy, children=kids)


NODE_TYPES.add("parallel", NodeType(
    "parallel", "tick every child each tick; succeed when all (policy: all) or one succeeded", (CHILDREN,),
    flow, build, fields={"policy": Rule(str, "all", choices=("all", "one")), "synchronise": Rule(bool, True)},
    classes=(py_trees.composites.Parallel,)))
