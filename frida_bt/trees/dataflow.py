"""Static checks on a plan: read-before-write, key types, try_each, resources.

Read-before-write is a forward dataflow analysis.  Each node maps the set of
keys certainly written when it starts to two sets: certainly written when it
*succeeds* and when it *fails* (``None`` where that outcome is impossible):

* a leaf adds its required outputs on success and ``last_failure`` on failure;
* a sequence threads success sets and fails with the meet over its children;
  a selector threads failure sets and succeeds with the meet;
* parallel children all start from the same set; with ``policy: all`` success
  is their union;
* retry, repeat and timeout keep their child's sets (a timeout may also fail
  on its own); invert swaps them; force_success/force_failure merge them;
* a guard's child starts from the success set of ``when``;
* try_each's child also sees its ``item`` key.

A required input port must be in the set its node starts from, on every path.
A node that starts from ``None`` can never run, which is reported too.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

from frida_bt.blackboard.keys import ALL_KEYS, LAST_FAILURE, Key
from frida_bt.errors import Problem, SourceMark
from frida_bt.trees.plan import PlanNode
from frida_bt.trees.spec import TreeSpec

Keys = frozenset[str] | None
"""Keys certainly written; None means the outcome cannot happen."""
LF = LAST_FAILURE.name


def meet(a: Keys, b: Keys) -> Keys:
    """Keys written on both of two alternative paths."""
    if a is None:
        return b
    if b is None:
        return a
    return a & b


def union(a: Keys, b: Keys) -> Keys:
    """Keys written when both of two parallel branches completed."""
    if a is None or b is None:
        return None
    return a | b


@dataclass(frozen=True)
class Use:
    """One use of a key by a port, for type checking and messages."""

    key: Key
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


def key_types(plan: PlanNode) -> dict[str, Key]:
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
            if p.type == "try_each":
                self._writers.setdefault(p.keys.get("item", ""), []).append(p.path)

    def run(self, p: PlanNode, s: Keys) -> tuple[Keys, Keys]:
        """Return the (success, failure) key sets of ``p`` started with ``s`` written."""
        if s is None:
            self._unreachable(p)
            return None, None
        for key, mark in p.needs:
            self._require(key, s, mark, f"include '{p.path}'")
        s = s | {k for k, _ in p.needs}
        if p.cls is not None:
            return self._leaf(p, s)
        handler = getattr(self, "_" + {"fallback": "selector"}.get(p.type, p.type))
        return handler(p, s)

    def _unreachable(self, p: PlanNode) -> None:
        # Reported once per parent: the first sibling that can never start stands for those after it.
        parent = p.path.rpartition("/")[0]
        if parent in self._dead:
            return
        self._dead.add(parent)
        self.problems.append(Problem(p.spec.mark, f"'{p.path}' can never run",
                                     "what runs before it never succeeds (e.g. force_failure in a sequence) "
                                     "or never fails (e.g. force_success in a selector)"))

    def _require(self, key: str, s: frozenset[str], mark: SourceMark, who: str) -> None:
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
                self._require(p.wiring[port.name], s, given.mark if given else p.spec.mark,
                              f"'{p.path}' (input '{port.name}')")
        written = {p.wiring[port.name] for port in p.cls.outputs if port.required}
        return s | written, s | {LF}

    def _sequence(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        cur: Keys = s
        fail: Keys = None
        for c in p.children:
            cur, f = self.run(c, cur)
            fail = meet(fail, f)
        return cur, fail

    def _selector(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        cur: Keys = s
        ok: Keys = None
        for c in p.children:
            o, cur = self.run(c, cur)
            ok = meet(ok, o)
        return ok, cur

    def _parallel(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        outs = [self.run(c, s) for c in p.children]
        ok: Keys = None
        fail: Keys = None
        for i, (o, f) in enumerate(outs):
            fail = meet(fail, f)
            if p.settings.get("policy") == "one":
                ok = meet(ok, o)
            else:
                ok = o if i == 0 else union(ok, o)
        return ok if outs else s, fail

    def _retry(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        return self.run(p.children[0], s)

    _repeat = _retry

    def _timeout(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        ok, fail = self.run(p.children[0], s)
        return ok, meet(fail, s | {LF})

    def _invert(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        ok, fail = self.run(p.children[0], s)
        return fail, ok

    def _force_success(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        ok, fail = self.run(p.children[0], s)
        return meet(ok, fail), None

    def _force_failure(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        ok, fail = self.run(p.children[0], s)
        return None, meet(ok, fail)

    def _guard(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        when_ok, when_fail = self.run(p.children[0], s)
        ok, fail = self.run(p.children[1], when_ok)
        return ok, meet(None if when_fail is None else when_fail | {LF}, fail)

    def _try_each(self, p: PlanNode, s: frozenset[str]) -> tuple[Keys, Keys]:
        if "candidates" in p.keys:
            self._require(p.keys["candidates"], s, p.spec.field_mark("candidates"), f"try_each '{p.path}'")
        item = {p.keys["item"]} if "item" in p.keys else set()
        ok, _ = self.run(p.children[0], s | item)
        return ok, s | {LF}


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


def check_try_each(plan: PlanNode, types: dict[str, Key]) -> list[Problem]:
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
