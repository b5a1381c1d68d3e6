"""The fields of composites and decorators: their types, defaults and ranges.

Each node type declares its fields as :class:`Rule` values (:mod:`frida_bt.trees.nodetypes`);
they drive checking (here), the JSON Schema and documentation, and building
(the builder reads the resolved settings).  Values may be ``$refs`` to tree
params or constants.
"""

from __future__ import annotations

from typing import Any

from frida_bt.errors import Problem
from frida_bt.trees.header import unknown
from frida_bt.trees.nodetypes import NODE_TYPES, REQUIRED, Rule
from frida_bt.trees.refs import REFERS_CODE, code_problems
from frida_bt.trees.scope import BAD, Scope, ref_mismatch
from frida_bt.trees.spec import COMMON_FIELDS, NodeSpec
from frida_bt.trees.values import Mismatch, check_range, coerce_field, type_name

__all__ = ["REQUIRED", "Rule", "structural_settings"]


def structural_settings(spec: NodeSpec, scope: Scope, problems: list[Problem]) -> dict[str, Any]:
    """Return the resolved settings of a composite or decorator; record problems for bad fields."""
    kind = NODE_TYPES.get(spec.type)
    rules = kind.fields
    allowed = kind.field_names + COMMON_FIELDS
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
