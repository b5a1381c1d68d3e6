"""Spec + param values -> a :class:`PlanNode` tree: every value resolved and checked.

The plan is the meeting point of validation and building.  Planning resolves
``$refs`` in each file's :class:`Scope`, checks structural fields and each
leaf's fields against its ``Params`` dataclass, wires ports to run-level keys
(through the remaps of enclosing includes) and inlines includes.  The
validator runs its dataflow checks on the plan; the builder instantiates it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from frida_bt.behaviours.base import BEHAVIOURS, Leaf
from frida_bt.errors import Problem, SourceMark
from frida_bt.trees.header import closest, unknown
from frida_bt.trees.refs import REFERS_CODE, REFERS_NODE, NodeRef, code_problems
from frida_bt.trees.scope import BAD, Scope, Unbound, check_value, params_hint, ref_mismatch
from frida_bt.trees.settings import structural_settings
from frida_bt.trees.nodetypes import NODE_TYPES, structural_names
from frida_bt.trees.spec import COMMON_FIELDS, INCLUDE, INCLUDE_FIELDS, FieldSpec, NodeSpec, Ref, TreeSpec
from frida_bt.trees.values import (
    FieldInfo, Mismatch, coerce_field, coerce_param, params_fields, range_problem, type_name,
)


@dataclass
class PlanNode:
    """One node to build: resolved settings, or a leaf class with its Params and port wiring."""

    spec: NodeSpec
    name: str
    path: str
    scope: Scope
    settings: dict[str, Any] = field(default_factory=dict)
    children: list[PlanNode] = field(default_factory=list)
    cls: type[Leaf] | None = None
    params: Any = None
    """The leaf's Params instance; None at validate time while a param is unbound."""
    wiring: dict[str, str] = field(default_factory=dict)
    """Leaf port -> run-level key name."""
    keys: dict[str, str] = field(default_factory=dict)
    """try_each 'candidates' and 'item' -> run-level key names."""
    needs: tuple[tuple[str, SourceMark], ...] = ()
    """Keys an include declares as its inputs (run-level name, where included)."""
    included: str = ""
    """The tree file this node is the root of, when an include put it here (drawings can collapse it)."""

    @property
    def type(self) -> str:
        """The node type as written in the file."""
        return self.spec.type

    def walk(self) -> list[PlanNode]:
        """Return this node and its descendants depth-first."""
        out = [self]
        for c in self.children:
            out.extend(c.walk())
        return out


class Planner:
    """Plans a whole tree, collecting every problem."""

    def __init__(self, *, require: bool = False) -> None:
        """``require``: plan for building (every param has its value; an optional one without default is null)."""
        self.problems: list[Problem] = []
        self.require = require
        self.complete = True
        """False when a node could not be planned (unknown behaviour, ...): dataflow checks would mislead."""
        self.node_refs: list[NodeRef] = []
        """Fields naming nodes, checked against the whole planned tree (:func:`refs.node_ref_problems`)."""

    def tree(self, tree: TreeSpec, values: dict[str, Any]) -> PlanNode | None:
        """Plan ``tree`` with its params' ``values`` (Unbound where not yet known)."""
        return self.node(tree.root, Scope(tree, values), "")

    def node(self, spec: NodeSpec, scope: Scope, parent: str) -> PlanNode | None:
        """Plan one node and its subtree."""
        if spec.type == INCLUDE:
            return self._include(spec, scope, parent)
        path = f"{parent}/{spec.name}" if parent else spec.name
        plan = PlanNode(spec, spec.name, path, scope)
        if spec.is_leaf:
            if self._leaf(plan):
                return plan
            self.complete = False
            return None
        plan.settings = structural_settings(spec, scope, self.problems)
        kind = NODE_TYPES.get(spec.type)
        if kind.check is not None:
            self.problems += kind.check(spec, plan.settings)
        for key in ("candidates", "item"):
            if isinstance(plan.settings.get(key), str):
                plan.keys[key] = scope.key(plan.settings[key])
        kids = [self.node(c, scope, path) for c in spec.children]
        plan.children = [k for k in kids if k is not None]
        if len(plan.children) == len(kids):
            return plan
        self.complete = False
        return None

    # ------------------------------------------------------------------ includes
    def _include(self, spec: NodeSpec, scope: Scope, parent: str) -> PlanNode | None:
        tree = spec.included
        assert tree is not None, "the loader resolves every include it keeps"
        for f in spec.fields.values():
            if f.name not in INCLUDE_FIELDS:
                message, hint = unknown("field", f.name, INCLUDE_FIELDS + COMMON_FIELDS, "'include'")
                self.problems.append(Problem(f.key_mark, message, hint))
        inner = Scope(tree, self._bind(spec, tree, scope), self._remap(spec), parent=scope)
        root = dataclasses.replace(tree.root, name=spec.name)
        plan = self.node(root, inner, parent)
        if plan is not None:
            plan.needs = tuple((inner.key(k), spec.mark) for k in tree.input_keys)
            plan.included = tree.path
        return plan

    def _bind(self, spec: NodeSpec, tree: TreeSpec, scope: Scope) -> dict[str, Any]:
        bound = {**self._inherited(spec, tree, scope), **(spec.value("params", {}) or {})}
        values: dict[str, Any] = {}
        for name, f in bound.items():
            pspec = tree.params.get(name)
            if pspec is None:
                message, _ = unknown("param", name, list(tree.params), f"'{tree.path}'")
                self.problems.append(Problem(f.key_mark, message, params_hint(tree)))
                continue
            # A bad binding stands in as Unbound so the included tree's $refs do not cascade.
            values[name] = Unbound(pspec.type)
            value, exact = scope.resolve(f.value, self.problems)
            if value is BAD:
                continue
            checked, why = check_value(pspec, value) if exact else _type_only(pspec.type, value)
            if why:
                self.problems.append(Problem(f.mark, f"param '{name}' of '{tree.path}': {why}", params_hint(tree)))
                continue
            if exact:
                values[name] = checked
        for name, pspec in tree.params.items():
            if name in values or name in bound:
                continue
            if pspec.has_default:
                values[name] = pspec.default
            else:
                if pspec.required:
                    self.problems.append(Problem(spec.mark, f"include of '{tree.path}' does not bind its required "
                                                 f"param '{name}'", f"add params: {{{name}: ...}}"))
                values[name] = Unbound(pspec.type) if pspec.required or not self.require else None
        return values

    def _inherited(self, spec: NodeSpec, tree: TreeSpec, scope: Scope) -> dict[str, FieldSpec]:
        """``inherit: true``: bind each param of ``tree`` that the including file also declares to ``$name``."""
        inherit = spec.fields.get("inherit")
        if inherit is None:
            return {}
        if not isinstance(inherit.value, bool):
            self.problems.append(Problem(inherit.mark, f"'inherit' of 'include' must be true or false, "
                                         f"got {inherit.value!r}"))
            return {}
        if not inherit.value:
            return {}
        shared = [name for name in tree.params if name in scope.tree.params]
        return {name: FieldSpec(name, Ref(name, inherit.mark), inherit.mark, inherit.key_mark) for name in shared}

    def _remap(self, spec: NodeSpec) -> dict[str, str]:
        remap = spec.value("remap", {}) or {}
        out = {}
        for name, f in remap.items():
            if "last_failure" in (name, f.value):
                self.problems.append(Problem(f.key_mark, "'last_failure' cannot be remapped",
                                             "every failure of a run goes to its one last_failure key"))
                continue
            out[name] = f.value
        return out

    # ------------------------------------------------------------------ leaves
    def _leaf(self, plan: PlanNode) -> bool:
        spec = plan.spec
        if spec.type not in BEHAVIOURS:
            self._unknown_behaviour(spec)
            for f in spec.fields.values():
                plan.scope.resolve(f.value, self.problems)  # still report unknown $refs
            return False
        cls = BEHAVIOURS.get(spec.type)
        before = len(self.problems)
        try:
            info = params_fields(cls.Params)
        except Exception as e:  # noqa: BLE001 - a broken Params class is reported, not raised
            self.problems.append(Problem(spec.mark, f"behaviour '{spec.type}' has unreadable Params: {e}"))
            return False
        values, exact = self._leaf_values(spec, info, plan.scope)
        plan.cls, plan.wiring = cls, self._wiring(spec, cls, plan.scope)
        # A leaf with bad fields stays in the plan (params None): its ports still take part in the
        # dataflow checks, and the builder never runs while any problem is recorded.
        if exact and len(self.problems) == before:
            try:
                plan.params = cls.Params(**values)
            except Exception as e:  # noqa: BLE001 - Params.__post_init__ may reject a combination
                self.problems.append(Problem(spec.mark, f"params of '{spec.type}' rejected: {e}"))
        return True

    def _unknown_behaviour(self, spec: NodeSpec) -> None:
        names = BEHAVIOURS.names()
        structural = structural_names()
        guess = closest(spec.type, names + structural)
        message = f"unknown behaviour '{spec.type}'" + (f" (did you mean '{guess}'?)" if guess else "")
        hint = "known behaviours: " + (", ".join(names) or "(none registered)")
        self.problems.append(Problem(spec.mark, message, hint + "; node types: " + ", ".join(structural)))

    def _leaf_values(self, spec: NodeSpec, info: dict[str, FieldInfo], scope: Scope) -> tuple[dict[str, Any], bool]:
        values: dict[str, Any] = {}
        exact = True
        hint = _fields_hint(spec.type, info)
        for name, f in spec.fields.items():
            fi = info.get(name)
            if fi is None:
                message, _ = unknown("field", name, list(info), f"'{spec.type}'")
                self.problems.append(Problem(f.key_mark, message, hint))
                continue
            value, ok = scope.resolve(f.value, self.problems)
            if value is BAD:
                continue
            try:
                value = coerce_field(value, fi.annotation)
            except Mismatch as e:
                why = str(e) if ok else ref_mismatch(f.value, scope, type_name(fi.annotation))
                self.problems.append(Problem(f.item_mark(e.index), f"field '{name}' of '{spec.type}': {why}", hint))
                continue
            why, index = range_problem(value, fi.min, fi.max, fi.choices) if ok else ("", None)
            if why:
                self.problems.append(Problem(f.item_mark(index), f"field '{name}' of '{spec.type}': {why}", hint))
                continue
            if ok and fi.refers == REFERS_CODE:
                self.problems += code_problems(f, spec.type, value)
            elif ok and fi.refers == REFERS_NODE:
                self.node_refs.append(NodeRef(f, spec.type, tuple(value) if not isinstance(value, str) else (value,)))
            values[name], exact = value, exact and ok
        for name, fi in info.items():
            if fi.required and name not in spec.fields:
                self.problems.append(Problem(spec.mark, f"'{spec.type}' is missing required field '{name}'", hint))
        return values, exact

    def _wiring(self, spec: NodeSpec, cls: type[Leaf], scope: Scope) -> dict[str, str]:
        wiring: dict[str, str] = {}
        for direction, ports, given in (("input", cls.inputs, spec.inputs), ("output", cls.outputs, spec.outputs)):
            by_name = {p.name: p for p in ports}
            for name, f in given.items():
                if name not in by_name:
                    message, _ = unknown(f"{direction} port", name, list(by_name), f"'{spec.type}'")
                    known = ", ".join(f"{p.name} ({p.key.type_name})" for p in ports) or "none"
                    self.problems.append(Problem(f.key_mark, message, f"{direction}s of '{spec.type}': {known}"))
        # A port that is both an input and an output (read-modify-write) has one key: the Leaf takes
        # one wiring map, so either side may rename it, but not to two different keys.
        defaults = {p.name: p.key.name for p in (*cls.outputs, *cls.inputs)}
        ins, outs = {p.name for p in cls.inputs}, {p.name for p in cls.outputs}
        for name, default in defaults.items():
            chosen = [g[name] for g, side in ((spec.inputs, ins), (spec.outputs, outs)) if name in side and name in g]
            if len({f.value for f in chosen}) > 1:
                a, b = chosen[0].value, chosen[1].value
                self.problems.append(Problem(chosen[1].mark, f"port '{name}' of '{spec.type}' is an input and an "
                                             f"output, so it has one key: got '{a}' and '{b}'"))
            wiring[name] = scope.key(chosen[0].value if chosen else default)
        return wiring


def _type_only(ptype: str, value: Any) -> tuple[Any, str]:
    try:
        return coerce_param(value, ptype), ""
    except Mismatch as e:
        return None, str(e)


def _fields_hint(leaf: str, info: dict[str, FieldInfo]) -> str:
    if not info:
        return f"'{leaf}' takes no fields"
    parts = [f"{f.name}: {type_name(f.annotation)}" + (" (required)" if f.required else "") for f in info.values()]
    return f"fields of '{leaf}': " + ", ".join(parts)
