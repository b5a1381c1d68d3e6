"""Param values and key names as seen from one tree file.

A :class:`Scope` is what ``$name`` and a key name mean inside one (possibly
included) tree: its params' values and the remaps of the includes that led to
it.  At validate time a required param may have no value yet; it is then an
:class:`Unbound` placeholder, checked by type but not by range.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from frida_bt import constants
from frida_bt.errors import Problem, SourceMark, TreeConfigError
from frida_bt.registry import suggest
from frida_bt.trees.header import closest
from frida_bt.trees.spec import ParamSpec, Ref, TreeSpec
from frida_bt.trees.values import Mismatch, check_range, coerce_param, parse_cli_value, sample_param

BAD: Any = object()
"""A value that could not be resolved (its problem is already recorded)."""


@dataclass(frozen=True)
class Unbound:
    """A param without a value at validate time; stands for any value of ``ptype``."""

    ptype: str


@dataclass
class Scope:
    """Params and key remaps of one tree file in one place of the whole tree."""

    tree: TreeSpec
    values: dict[str, Any]
    remap: dict[str, str] = field(default_factory=dict)
    parent: Scope | None = None

    def key(self, name: str) -> str:
        """Return the run-level key name that ``name`` in this file means."""
        local = self.remap.get(name, name)
        return self.parent.key(local) if self.parent is not None else local

    def resolve(self, value: Any, problems: list[Problem]) -> tuple[Any, bool]:
        """Return (value with $refs replaced, exact); exact is False when an Unbound param stood in."""
        if isinstance(value, tuple):
            parts = [self.resolve(v, problems) for v in value]
            if any(p[0] is BAD for p in parts):
                return BAD, False
            return tuple(p[0] for p in parts), all(p[1] for p in parts)
        if isinstance(value, dict):
            return value, True
        if not isinstance(value, Ref):
            return value, True
        return self._ref(value, problems)

    def _ref(self, ref: Ref, problems: list[Problem]) -> tuple[Any, bool]:
        if ref.is_constant:
            known = _constants()
            if ref.name in known:
                return _frozen(known[ref.name]), True
            guess = closest(ref.name, known)
            problems.append(Problem(ref.mark, f"unknown constant '${ref.name}'"
                                    + (f" (did you mean '${guess}'?)" if guess else ""),
                                    "constants are the UPPER_CASE names of frida_bt.constants"))
            return BAD, False
        if ref.name in self.values:
            v = self.values[ref.name]
            if isinstance(v, Unbound):
                return sample_param(v.ptype), False
            return v, True
        guess = closest(ref.name, self.tree.params)
        problems.append(Problem(ref.mark, f"unknown param '${ref.name}'"
                                + (f" (did you mean '${guess}'?)" if guess else ""),
                                params_hint(self.tree)))
        return BAD, False


def ref_mismatch(value: Any, scope: Scope, expected: str) -> str:
    """Say why a value holding an unbound ``$param`` does not fit ``expected``."""
    refs = [v for v in (value if isinstance(value, tuple) else (value,)) if isinstance(v, Ref)]
    unbound = [r for r in refs if isinstance(scope.values.get(r.name), Unbound)]
    if not unbound:
        return f"expected {expected}"
    r = unbound[0]
    ptype = scope.values[r.name].ptype
    article = "an" if ptype[0] in "aeiou" else "a"
    return f"expected {expected}, got '${r.name}' ({article} {ptype} param)"


@functools.cache
def _constants() -> dict[str, Any]:
    return constants.public_constants()


def _frozen(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(value)
    return value


def params_hint(tree: TreeSpec) -> str:
    """Return 'params of <tree>: a: int = 3, b: str (required)' for hints."""
    if not tree.params:
        return f"tree '{tree.name}' declares no params"
    return f"params of '{tree.name}': " + ", ".join(p.describe() for p in tree.params.values())


def bind_params(tree: TreeSpec, given: Mapping[str, Any] | None, *,
                require: bool) -> tuple[dict[str, Any], list[Problem]]:
    """Return the values of ``tree``'s params from ``given`` and defaults, and the problems.

    ``require``: a required param without a value is a problem (load time)
    rather than :class:`Unbound` (validate time).
    """
    problems: list[Problem] = []
    values: dict[str, Any] = {}
    where = SourceMark(tree.path)
    for name, value in (given or {}).items():
        spec = tree.params.get(name)
        if spec is None:
            guess = suggest(str(name), list(tree.params))
            problems.append(Problem(where, f"unknown param '{name}'" + (f" ({guess})" if guess else ""),
                                    params_hint(tree)))
            continue
        checked, why = check_value(spec, value)
        if why:
            problems.append(Problem(spec.mark, f"param '{name}': {why}", params_hint(tree)))
            continue
        values[name] = checked
    for name, spec in tree.params.items():
        if name in values:
            continue
        if spec.has_default:
            values[name] = spec.default
        elif not require:
            values[name] = Unbound(spec.type)
        elif spec.required:
            problems.append(Problem(where, f"required param '{name}' has no value",
                                    f"pass {name}=<{spec.type}>; " + params_hint(tree)))
            values[name] = Unbound(spec.type)
        else:
            values[name] = None  # optional without a default: $name is null
    return values, problems


def check_value(spec: ParamSpec, value: Any) -> tuple[Any, str]:
    """Return (``value`` coerced to the param's type, why it does not fit or '')."""
    if isinstance(value, list):
        value = tuple(value)
    try:
        value = coerce_param(value, spec.type)
    except Mismatch as e:
        return None, str(e)
    return value, check_range(value, spec.min, spec.max, spec.choices)


def parse_cli_params(tree: TreeSpec, args: Iterable[str]) -> dict[str, Any]:
    """Parse ``["k=v", ...]`` typed by ``tree``'s header; TreeConfigError listing the valid params."""
    problems: list[Problem] = []
    out: dict[str, Any] = {}
    where = SourceMark(tree.path)
    for arg in args:
        name, sep, text = arg.partition("=")
        name = name.strip()
        if not sep or not name:
            problems.append(Problem(where, f"expected k=v, got {arg!r}", params_hint(tree)))
            continue
        spec = tree.params.get(name)
        if spec is None:
            guess = suggest(name, list(tree.params))
            problems.append(Problem(where, f"unknown param '{name}'" + (f" ({guess})" if guess else ""),
                                    params_hint(tree)))
            continue
        try:
            value = parse_cli_value(text, spec.type)
        except Mismatch as e:
            problems.append(Problem(where, f"param '{name}': {e}", params_hint(tree)))
            continue
        checked, why = check_value(spec, value)
        if why:
            problems.append(Problem(where, f"param '{name}': {why}", params_hint(tree)))
            continue
        out[name] = checked
    if problems:
        raise TreeConfigError(problems)
    return out
