"""``switch``: run the case whose label is a value, or the code of the run's last failure.

    switch:
      value: $first_config            # a value: a $param, fixed once the tree is built
      cases: {top: {...}, frontal: {...}}
      default: {...}                  # optional: without it, no matching case fails the switch

    switch:
      match: failure                  # the last failure's code, read when the switch starts
      cases: {GRASP_SLIPPED: {...}, COLLISION: {...}}

Recovery by code then reads as what it means, where a selector of
``failure_is`` conditions matched names.  The case labels of ``match: failure``
are checked against the registry of failure codes.  The case is chosen when
the switch starts and kept while it runs.
"""

from __future__ import annotations

from typing import Any

from collections.abc import Iterator

import py_trees
from py_trees.common import Status

from frida_bt.blackboard.access import RunKeys
from frida_bt.errors import Problem
from frida_bt.blackboard.keys import LAST_FAILURE
from frida_bt.trees.nodetypes.base import CASES, NODE_TYPES, Keys, NodeType, Rule, meet, tick_chosen
from frida_bt.trees.refs import code_problems
from frida_bt.types import Failure

ON_VALUE, ON_FAILURE = "value", "failure"


class Switch(py_trees.composites.Composite):
    """Children are the cases in order, then the default if any; ``labels`` name the cases."""

    def __init__(self, name: str, children: list[py_trees.behaviour.Behaviour], labels: tuple[str, ...], *,
                 value: str | None, on_failure: bool, has_default: bool, namespace: str) -> None:
        """``value``: the fixed value to match; ``on_failure``: match the last failure's code instead."""
        super().__init__(name, children)
        self.labels, self.value, self.on_failure, self.has_default = labels, value, on_failure, has_default
        self._keys = RunKeys(name, namespace, [LAST_FAILURE.name])
        self._case: py_trees.behaviour.Behaviour | None = None

    def chosen(self) -> py_trees.behaviour.Behaviour | None:
        """The case to run now: the one labelled with the value (or code), else the default, else None."""
        key = self.value
        if self.on_failure:
            failure = self._keys.find(LAST_FAILURE.name)
            key = failure.code if isinstance(failure, Failure) else None
        if key in self.labels:
            return self.children[self.labels.index(key)]
        return self.children[-1] if self.has_default else None

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Choose the case when starting, then tick it (returning its tick while it runs, one
        generator layer fewer for every node below, as an if does)."""
        if self.status == Status.RUNNING and self._case is not None:
            return tick_chosen(self, self._case)
        return self._start()

    def _start(self) -> Iterator[py_trees.behaviour.Behaviour]:
        self.initialise()
        self._case = self.chosen()
        if self._case is None:
            self.stop(Status.FAILURE)
            yield self
            return
        yield from tick_chosen(self, self._case)


def flow(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:  # see base.FlowFn
    """Any case may run, from what was written before; without a default, no match fails at once."""
    ok: Keys = None
    fail: Keys = None if len(p.children) > len(p.spec.labels) else s
    for c in p.children:
        o, f = analysis.run(c, s)
        ok, fail = meet(ok, o), meet(fail, f)
    return ok, fail


def check(spec: Any, settings: Any) -> list[Problem]:  # see base.CheckFn
    """``match: failure`` labels must be registered failure codes; ``match: value`` needs a value."""
    if settings.get("match") == ON_FAILURE:
        return [p for f in spec.labels for p in code_problems(f, "switch", f.value)]
    if settings.get("value") is None and "value" not in spec.fields:
        return [Problem(spec.mark, "'switch' needs 'value:' (or 'match: failure')")]
    return []


def build(builder: Any, p: Any, kids: list[Any]) -> Any:  # see base.BuildFn
    """A Switch over the built cases."""
    labels = tuple(f.value for f in p.spec.labels)
    return Switch(p.name, kids, labels, value=p.settings.get("value"), on_failure=p.settings["match"] == ON_FAILURE,
                  has_default=len(kids) > len(labels), namespace=builder.namespace)


def label(node: Any) -> str:
    """'switch on failure' or "switch 'top'"."""
    return "switch on failure" if node.on_failure else f"switch {node.value!r}"


NODE_TYPES.add("switch", NodeType(
    "switch", "run the case labelled with 'value' (or, match: failure, the last failure's code), else 'default'",
    (CASES, "default"), flow, build, optional_slots=("default",),
    fields={"match": Rule(str, ON_VALUE, choices=(ON_VALUE, ON_FAILURE)), "value": Rule(str, None)},
    classes=(Switch,), label=label, check=check))
