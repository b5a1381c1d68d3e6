"""The fields of composites and decorators: their types, defaults and ranges.

One table, :data:`RULES`, drives checking (here), documentation
(``docs/tree-format.md``) and building (``build.py`` reads the resolved
settings).  Values may be ``$refs`` to tree params or constants.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from frida_bt.errors import Problem
from frida_bt.trees.header import unknown
from frida_bt.trees.refs import REFERS_CODE, code_problems
from frida_bt.trees.scope import BAD, Scope, ref_mismatch
from frida_bt.trees.spec import COMMON_FIELDS, NODE_FIELDS, NodeSpec
from frida_bt.trees.values import Mismatch, check_range, coerce_field, type_name
from frida_bt.types import Code

REQUIRED: Any = object()


@dataclass(frozen=True)
class Rule:
    """One structural field: Python type, default (REQUIRED if none), bounds, choices."""

    type: type
    default: Any = REQUIRED
    min: float | None = None
    choices: tuple[Any, ...] | None = None
    positive: bool = False
    """Strictly greater than zero (seconds, budgets)."""
    refers: str = ""
    """'code': the value must be a registered failure code (see :mod:`frida_bt.trees.refs`)."""


_MEMORY = {"memory": Rule(bool, True)}
RULES: dict[str, dict[str, Rule]] = {
    "sequence": _MEMORY,
    "selector": _MEMORY,
    "fallback": _MEMORY,
    "parallel": {"policy": Rule(str, "all", choices=("all", "one")), "synchronise": Rule(bool, True)},
    "retry": {"attempts": Rule(int, min=1)},
    "repeat": {"count": Rule(int, min=1)},
    "timeout": {"seconds": Rule(float, positive=True)},
    "invert": {},
    "force_success": {},
    "force_failure": {},
    "guard": {},
    "try_each": {
        "candidates": Rule(str),
        "item": Rule(str),
        "max": Rule(int, None, min=1),
        "budget": Rule(float, None, positive=True),
        "exhausted_code": Rule(str, Code.CANDIDATES_EXHAUSTED, refers=REFERS_CODE),
    },
}


def structural_settings(spec: NodeSpec, scope: Scope, problems: list[Problem]) -> dict[str, Any]:
    """Return the resolved settings of a composite or decorator; record problems for bad fields."""
    rules = RULES[spec.type]
    allowed = NODE_FIELDS[spec.type] + COMMON_FIELDS
    out: dict[str, Any] = {}
    for name, f in spec.fields.items():
        rule = rules.get(name)
        if rule is None:
            message, hint = unknown("field", name, allowed, f"'{spec.type}'")
            problems.append(Problem(f.key_mark, message, hint))
            continue
        value, exact = scope.resolve(f.value, problems)
        if value is BAD:
            continue
        value, why = _check(value, rule, exact)
        if why and not exact:
            why = ref_mismatch(f.value, scope, type_name(rule.type))
        if why:
            problems.append(Problem(f.mark, f"field '{name}' of '{spec.type}': {why}"))
            continue
        if exact and rule.refers == REFERS_CODE:
            problems += code_problems(f, spec.type, value)
        out[name] = value
    for name, rule in rules.items():
        if name in out or name in spec.fields:
            continue
        if rule.default is REQUIRED:
            problems.append(Problem(spec.mark, f"'{spec.type}' is missing required field '{name}'",
                                    f"fields of '{spec.type}': " + ", ".join(rules)))
        else:
            out[name] = rule.default
    return out


def _check(value: Any, rule: Rule, exact: bool) -> tuple[Any, str]:
    """Return (the value as the rule's type, why it does not fit or '')."""
    try:
        value = coerce_field(value, rule.type)
    except Mismatch as e:
        return None, str(e)
    if not exact:
        return value, ""  # an unbound $param: its type fits, its range is checked once it has a value
    why = check_range(value, rule.min, None, rule.choices)
    if not why and rule.positive and value <= 0:
        why = f"{value!r} must be greater than 0"
    return value, why
