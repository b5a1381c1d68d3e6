"""Static checks on a plan: read-before-write, key types, try_each, resources.

Read-before-write is a forward dataflow analysis.  Each node maps the set of
keys certainly written when it starts to two sets: certainly written when it
*succeeds* and when it *fails* (``None`` where that outcome is impossible):

* a leaf adds its required outputs on success and ``last_failure`` on failure;
* a structural node follows its node type's ``flow`` rule (one module each in
  :mod:`frida_bt.trees.nodetypes`): a sequence threads success sets and fails
  with the meet over its children, a selector threads failure sets, parallel
  children all start from the same set, retry/repeat/timeout keep their child's
  sets, invert swaps them, force_* merge them, a guard's child and an if's
  ``then`` start from the condition's success set (``else`` from its failure
  set), try_each's child also sees its ``item`` key.

A required input port must be in the set its node starts from, on every path.
A node that starts from ``None`` can never run, which is reported too.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Any

from frida_bt.blackboard.keys import ALL_KEYS, Key
from frida_bt.errors import Problem, SourceMark
from frida_bt.trees.nodetypes import NODE_TYPES
from frida_bt.trees.nodetypes.base import LF, Keys, meet, union
from frida_bt.trees.plan import PlanNode
from frida_bt.trees.spec import TreeSpec

__all__ = ["Keys", "meet", "union", "check_flow", "check_key_types", "check_try_each", "check_resources",
           "key_types", "key_uses"]


@dataclass(frozen=True)
class Use:
    """One use of a key by a port, for type checking and messages."""

    key: Key[Any]
    mark: SourceMark
    who: str


def key_uses(plan: PlanNode) -> dict[str, list[Use]]:
    """Return every port use of every run-level key, in file order."""
    uses: dict[str, list[Use]] = {}
    for p in plan.walk():
        if p.cls is None:
            continue
        sides = (("input", p.cls.inputs, p.spec.inputs), ("output", p.cls.outputs, p.spec.outputs))
        for direction, ports, given in sides:
            for port in ports:
                mark = given[port.name].mark if port.name in given else p.spec.mark
                who = f"{direction} '{port.name}' of '{p.path}'"
                uses.setdefault(p.wiring[port.name], []).append(Use(port.key, mark, who))
    return uses


def key_types(plan: PlanNode) -> dict[str, Key[Any]]:
    """Return the declared Key of every run-level key: the first port's, else the well-known one."""
    out = {name: uses[0].key for name, uses in key_uses(plan).items()}
    for name, key in ALL_KEYS.items():
        out.setdefault(name, key)
    return out


class Flow:
    """Runs the read-before-write analysis over a plan."""

    def __init__(self, plan: PlanNode) -> None:
        self.problems: list[Problem] = []
        self._dead: set[str] = set()
        self._writers: dict[str, list[str]] = {}
        for p in plan.walk():
            for port in p.cls.outputs if p.cls is not None else ():
                self._writers.setdefault(p.wiring[port.name], []).append(p.path)
            if "item" in p.keys:  # try_each writes its item
                self._writers.setdefault(p.keys.get("item", ""), []).append(p.path)

    def run(self, p: PlanNode, s: Keys) -> tuple[Keys, Keys]:
        """Return the (success, failure) key sets of ``p`` started with ``s`` written."""
        if s is None:
            self._unreachable(p)
            return None, None
        for key, mark in p.needs:
            self.require(key, s, mark, f"include '{p.path}'")
        s = s | {k for k, _ in p.needs}
        if p.cls is not None:
            return self._leaf(p, s)
        return NODE_TYPES.get(p.type).flow(self, p, s)

    def _unreachable(self, p: PlanNode) -> None:
        # Reported once per parent: the first sibling that can never start stands for those after it.
        parent = p.path.rpartition("/")[0]
        if parent in self._dead:
            return
        self._dead.add(parent)
        self.problems.append(Problem(p.spec.mark, f"'{p.path}' can never run",
                                     "what runs before it never succeeds (e.g. force_failure in a sequence) "
                                     "or never fails (e.g. force_success in a selector)"))

    def require(self, key: str, s: frozenset[str], mark: SourceMark, who: str) -> None:
        """Record a problem unless ``key`` is in ``s`` (written on every path to here)."""
        if key in s:
            return
        writers = self._writers.get(key, [])
        hint = (f"written by {', '.join(writers)}, but not on every path before this node" if writers
                else f"nothing writes '{key}': list it in the tree's 'inputs:' or wire the port to another key")
        self.problems.append(Problem(mark, f"{who} reads '{key}' before it is written", hint))

    def _leaf(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        assert p.cls is not None
        for port in p.cls.inputs:
            if port.required:
                given = p.spec.inputs.get(port.name)
                self.require(p.wiring[port.name], s, given.mark if given else p.spec.mark,
                             f"'{p.path}' (input '{port.name}')")
        written = {p.wiring[port.name] for port in p.cls.outputs if port.required}
        return s | written, s | {LF}


def check_flow(tree: TreeSpec, plan: PlanNode) -> list[Problem]:
    """Return the read-before-write problems of a plan, and outputs never written on success."""
    flow = Flow(plan)
    ok, _ = flow.run(plan, frozenset(tree.input_keys))
    for f in tree.outputs:
        if ok is not None and f.value not in ok:
            flow.problems.append(Problem(f.mark, f"output '{f.value}' is not written on every successful path",
                                         "write it in every branch that can succeed, or drop it from 'outputs:'"))
    return flow.problems


def check_key_types(plan: PlanNode) -> list[Problem]:
    """Return conflicts between the Key types that ports (and well-known keys) give one key name."""
    problems = []
    for name, uses in key_uses(plan).items():
        first = uses[0]
        known = ALL_KEYS.get(name)
        if known is not None and (known.type, known.many) != (first.key.type, first.key.many):
            problems.append(Problem(first.mark, f"key '{name}' holds {known.type_name} (blackboard/keys.py) but "
                                    f"{first.who} uses it as {first.key.type_name}", "wire the port to another key"))
        for use in uses[1:]:
            if (use.key.type, use.key.many) != (first.key.type, first.key.many):
                problems.append(Problem(use.mark, f"key '{name}' is used as {use.key.type_name} by {use.who} but as "
                                        f"{first.key.type_name} by {first.who} at {first.mark}",
                                        "one key holds one type: wire one of the ports to another key"))
    return problems


def check_try_each(plan: PlanNode, types: dict[str, Key[Any]]) -> list[Problem]:
    """Return problems with try_each keys: candidates must be a tuple whose items fit ``item``."""
    problems = []
    for p in plan.walk():
        if p.type != "try_each" or len(p.keys) != 2:
            continue
        cand, item = types.get(p.keys["candidates"]), types.get(p.keys["item"])
        mark = p.spec.field_mark("candidates")
        if cand is not None and not cand.many:
            problems.append(Problem(mark, f"try_each candidates '{p.keys['candidates']}' holds one "
                                    f"{cand.type_name}, not a tuple of candidates", "use a key that holds a tuple"))
        elif cand is not None and item is not None and (item.many or item.type is not cand.type):
            problems.append(Problem(p.spec.field_mark("item"), f"try_each item '{p.keys['item']}' holds "
                                    f"{item.type_name} but candidates '{p.keys['candidates']}' holds {cand.type_name}",
                                    f"the item key must hold one {cand.type.__name__}"))
    return problems


def check_resources(plan: PlanNode) -> list[Problem]:
    """Return parallel nodes whose branches command the same resource (arm, gripper, camera)."""
    problems = []
    for p in plan.walk():
        if p.type != "parallel":
            continue
        owned = [(c, _resources(c)) for c in p.children]
        for (a, ra), (b, rb) in combinations(owned, 2):
            for res in sorted(ra & rb):
                problems.append(Problem(b.spec.mark, f"parallel branches '{a.name}' and '{b.name}' of '{p.path}' "
                                        f"both command the {res}", "run them in a sequence instead"))
    return problems


def _resources(p: PlanNode) -> frozenset[str]:
    out: set[str] = set()
    for n in p.walk():
        if n.cls is not None:
            out |= set(getattr(n.cls, "resources", ()))
    return frozenset(out)
