"""Typed values: tree params, leaf Params fields and ``k=v`` from the CLI.

A tree param declares one of :data:`~frida_bt.trees.spec.PARAM_TYPES`; a
leaf field declares a Python annotation on its frozen ``Params`` dataclass.
Both are checked here with one rule set, so that ``attempts: 3`` in a file,
``attempts=3`` on the command line and ``attempts=3`` from Python agree.
YAML lists become tuples because Params are frozen and hashable.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from collections.abc import Mapping
from typing import Any

import yaml

from frida_bt.trees.spec import PARAM_TYPES

_SAMPLES: dict[str, Any] = {
    "str": "x", "int": 0, "float": 0.0, "bool": False, "list[str]": ("x",), "list[float]": (0.0,),
}
_TRUE = ("true", "1", "yes", "on")
_FALSE = ("false", "0", "no", "off")


class Mismatch(ValueError):
    """A value does not fit the declared type; the message says what was expected.

    ``index`` is the position of the offending item when the value is a list.
    """

    def __init__(self, message: str, index: int | None = None) -> None:
        super().__init__(message)
        self.index = index


def is_number(value: Any) -> bool:
    """Whether ``value`` is an int or float, but not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def describe(value: Any) -> str:
    """Return a short human name of a value's type for messages."""
    if isinstance(value, (list, tuple)):
        return "list"
    if value is None:
        return "null"
    return {"str": "string", "dict": "mapping"}.get(type(value).__name__, type(value).__name__)


# ----------------------------------------------------------------------------- tree params


def coerce_param(value: Any, ptype: str) -> Any:
    """Return ``value`` as tree param type ``ptype``; Mismatch when it does not fit."""
    if ptype == "str" and isinstance(value, str):
        return value
    if ptype == "int" and isinstance(value, int) and not isinstance(value, bool):
        return value
    if ptype == "float" and is_number(value):
        return float(value)
    if ptype == "bool" and isinstance(value, bool):
        return value
    if ptype.startswith("list[") and isinstance(value, (list, tuple)):
        item = ptype[5:-1]
        return tuple(coerce_param(v, item) for v in value)
    raise Mismatch(f"expected {ptype}, got {describe(value)} {value!r}")


def sample_param(ptype: str) -> Any:
    """Return a representative value of ``ptype``, to type-check a param that has no value yet."""
    return _SAMPLES[ptype]


def check_range(value: Any, lo: float | None, hi: float | None, choices: tuple[Any, ...] | None) -> str:
    """Return why ``value`` is out of range or not among ``choices``, or ''."""
    return range_problem(value, lo, hi, choices)[0]


def range_problem(value: Any, lo: float | None, hi: float | None,
                  choices: tuple[Any, ...] | None) -> tuple[str, int | None]:
    """Return (why ``value`` is out of range, the list index of the bad item or None); ('', None) if fine."""
    items = value if isinstance(value, tuple) else (value,)
    for i, v in enumerate(items):
        why = ""
        if choices is not None and v not in choices:
            why = f"{v!r} is not one of {', '.join(repr(c) for c in choices)}"
        elif lo is not None and is_number(v) and v < lo:
            why = f"{v!r} is below the minimum {lo:g}"
        elif hi is not None and is_number(v) and v > hi:
            why = f"{v!r} is above the maximum {hi:g}"
        if why:
            return why, i if isinstance(value, tuple) else None
    return "", None


def parse_cli_value(text: str, ptype: str) -> Any:
    """Parse the text of ``k=v`` into ``ptype``; Mismatch when it does not parse."""
    if ptype == "str":
        return text
    if ptype == "int":
        try:
            return int(text)
        except ValueError:
            raise Mismatch(f"expected int, got {text!r}") from None
    if ptype == "float":
        try:
            return float(text)
        except ValueError:
            raise Mismatch(f"expected float, got {text!r}") from None
    if ptype == "bool":
        low = text.strip().lower()
        if low in _TRUE or low in _FALSE:
            return low in _TRUE
        raise Mismatch(f"expected bool (true/false/1/0/yes/no), got {text!r}")
    return _parse_cli_list(text, ptype)


def _parse_cli_list(text: str, ptype: str) -> tuple[Any, ...]:
    item = ptype[5:-1]
    stripped = text.strip()
    if stripped.startswith("["):
        try:
            raw = yaml.safe_load(stripped)
        except yaml.YAMLError:
            raise Mismatch(f"expected {ptype} as [a, b] or a,b, got {text!r}") from None
        if not isinstance(raw, list):
            raise Mismatch(f"expected {ptype}, got {text!r}")
        if item == "str":
            raw = [v if isinstance(v, str) else str(v) for v in raw]
        listed: tuple[Any, ...] = coerce_param(raw, ptype)
        return listed
    parts = [p.strip() for p in stripped.split(",")] if stripped else []
    return tuple(parse_cli_value(p, item) for p in parts)


# ----------------------------------------------------------------------------- leaf Params


@dataclasses.dataclass(frozen=True)
class FieldInfo:
    """What validation needs of one Params field."""

    name: str
    annotation: Any
    required: bool
    doc: str = ""
    min: float | None = None
    max: float | None = None
    choices: tuple[Any, ...] | None = None
    refers: str = ""
    """What the text names: 'code' (a failure code), 'node' (a node name), or ''."""


@functools.cache
def params_fields(params_cls: type) -> dict[str, FieldInfo]:
    """Return the fields of a frozen Params dataclass with their resolved types and metadata (cached per class)."""
    hints = typing.get_type_hints(params_cls)
    out = {}
    for f in dataclasses.fields(params_cls):
        meta: Mapping[str, Any] = f.metadata or {}
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        out[f.name] = FieldInfo(f.name, hints.get(f.name, Any), required, meta.get("doc", ""),
                                meta.get("min"), meta.get("max"), meta.get("choices"), meta.get("refers", ""))
    return out


def type_name(tp: Any) -> str:
    """Return a readable name of an annotation: 'float', 'list of str', 'str or null'."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {type_name(args[0])}"
        return f"list of {len(args)} ({', '.join(type_name(a) for a in args)})"
    if origin in (typing.Union, types.UnionType):
        return " or ".join("null" if a is type(None) else type_name(a) for a in args)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    if tp is Any or tp is object:
        return "any"
    return getattr(tp, "__name__", str(tp))


def coerce_field(value: Any, tp: Any) -> Any:
    """Return ``value`` converted to annotation ``tp`` (lists to tuples, int to float); Mismatch if not."""
    if tp is Any or tp is object:
        return _freeze(value)
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        return _coerce_union(value, tp, args)
    if origin is typing.Literal:
        if any(type(value) is type(a) and value == a for a in args):
            return value
        raise Mismatch(f"expected {type_name(tp)}, got {value!r}")
    if origin is tuple:
        return _coerce_tuple(value, tp, args)
    if tp is float and is_number(value):
        return float(value)
    if tp is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    if tp in (str, bool) and type(value) is tp:
        return value
    if isinstance(tp, type) and tp not in (int, float, str, bool) and isinstance(value, tp):
        return value
    raise Mismatch(f"expected {type_name(tp)}, got {describe(value)} {_short(value)}")


def _coerce_union(value: Any, tp: Any, args: tuple[Any, ...]) -> Any:
    if value is None and type(None) in args:
        return None
    for a in args:
        if a is type(None):
            continue
        try:
            return coerce_field(value, a)
        except Mismatch:
            continue
    raise Mismatch(f"expected {type_name(tp)}, got {describe(value)} {_short(value)}")


def _coerce_tuple(value: Any, tp: Any, args: tuple[Any, ...]) -> tuple[Any, ...]:
    if not isinstance(value, (list, tuple)):
        raise Mismatch(f"expected {type_name(tp)}, got {describe(value)} {_short(value)}")
    if args and args[-1] is not Ellipsis and len(args) != len(value):
        raise Mismatch(f"expected {type_name(tp)}, got a list of {len(value)}")
    if not args:
        frozen: tuple[Any, ...] = _freeze(value)
        return frozen
    types_ = [args[0]] * len(value) if args[-1] is Ellipsis else list(args)
    out = []
    for i, (v, a) in enumerate(zip(value, types_)):
        try:
            out.append(coerce_field(v, a))
        except Mismatch as e:
            raise Mismatch(str(e), i) from None
    return tuple(out)


def _freeze(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    return value


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def check_param_spec_type(ptype: str) -> str:
    """Return a problem message when ``ptype`` is not a tree param type, or ''."""
    if ptype in PARAM_TYPES:
        return ""
    return f"unknown param type {ptype!r}; use one of {', '.join(PARAM_TYPES)}"
