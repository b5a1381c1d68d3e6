"""The tree file's header: ``tree``, ``description``, typed ``params``, ``inputs``, ``outputs``.

Also home of the small mapping helpers the node reader shares: every mapping
key must be a plain string and appear once (PyYAML silently keeps the last
of two equal keys; we report it).
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import yaml

from frida_bt.errors import Problem, SourceMark
from frida_bt.registry import suggest
from frida_bt.trees.spec import FieldSpec, ParamSpec, Ref
from frida_bt.trees.values import Mismatch, check_param_spec_type, check_range, coerce_param, is_number
from frida_bt.trees.yamlsrc import mark_of, plain

HEADER_KEYS = ("tree", "description", "params", "inputs", "outputs", "root")
PARAM_KEYS = ("type", "default", "required", "doc", "min", "max", "choices")
IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
PARAM_NAME = re.compile(r"^[a-z_][a-z0-9_]*$")


@dataclass(frozen=True)
class Header:
    """The parsed header and where the root node is."""

    name: str
    description: str
    params: dict[str, ParamSpec]
    inputs: tuple[FieldSpec, ...]
    outputs: tuple[FieldSpec, ...]
    root_node: yaml.Node
    root_mark: SourceMark


def closest(name: str, known: Iterable[str]) -> str:
    """Return the known name closest to ``name``, or '' when none is close."""
    close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
    return close[0] if close else ""


def unknown(what: str, name: str, known: tuple[str, ...] | list[str], owner: str = "") -> tuple[str, str]:
    """Return (message, hint) for an unknown name: "unknown field 'x' of 'y' (did you mean 'z'?)", "known: ..."."""
    guess = suggest(name, list(known))
    message = f"unknown {what} '{name}'" + (f" of {owner}" if owner else "") + (f" ({guess})" if guess else "")
    return message, f"known: {', '.join(known) or 'none'}"


def items(node: yaml.Node, file: str, problems: list[Problem], what: str) -> list[tuple[str, yaml.Node, yaml.Node]]:
    """Return a mapping node's (key, key node, value node); report bad and repeated keys."""
    if not isinstance(node, yaml.MappingNode):
        problems.append(Problem(mark_of(file, node.start_mark), f"{what} must be a mapping"))
        return []
    out: list[Any] = []
    seen: dict[str, Any] = {}
    for k, v in node.value:
        if not isinstance(k, yaml.ScalarNode) or not isinstance(plain(k, file), str) or not k.value:
            problems.append(Problem(mark_of(file, k.start_mark), f"keys of {what} must be names"))
            continue
        if k.value in seen:
            problems.append(Problem(mark_of(file, k.start_mark),
                                    f"'{k.value}' appears twice in {what} (first at {seen[k.value]})"))
            continue
        seen[k.value] = mark_of(file, k.start_mark)
        out.append((k.value, k, v))
    return out


def is_null(node: yaml.Node) -> bool:
    """Whether a node is YAML null (``~``, ``null`` or nothing)."""
    return isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null"


def read_header(doc: yaml.Node, file: str, problems: list[Problem]) -> Header | None:
    """Read the header of a tree document; None when it has no usable ``tree`` or ``root``."""
    start = mark_of(file, doc.start_mark)
    if not isinstance(doc, yaml.MappingNode):
        problems.append(Problem(start, "a tree file must be a mapping with 'tree:' and 'root:'"))
        return None
    fields = {}
    for key, knode, vnode in items(doc, file, problems, "the tree file"):
        if key not in HEADER_KEYS:
            message, hint = unknown("tree file key", key, HEADER_KEYS)
            problems.append(Problem(mark_of(file, knode.start_mark), message, hint))
            continue
        fields[key] = vnode
    name = _tree_name(fields.get("tree"), file, start, problems)
    description = _text(fields.get("description"), file, problems, "description")
    params = _params(fields.get("params"), file, problems)
    inputs = _key_list(fields.get("inputs"), file, problems, "inputs")
    outputs = _key_list(fields.get("outputs"), file, problems, "outputs")
    if "root" not in fields:
        problems.append(Problem(start, "tree file has no 'root:'", "add 'root:' with exactly one node"))
        return None
    if name is None:
        return None
    return Header(name, description, params, inputs, outputs, fields["root"], mark_of(file, fields["root"].start_mark))


def _tree_name(node: yaml.Node | None, file: str, start: SourceMark, problems: list[Problem]) -> str | None:
    if node is None:
        problems.append(Problem(start, "tree file has no 'tree:' name", "add 'tree: <identifier>' at the top"))
        return None
    value = plain(node, file)
    if not isinstance(value, str) or not IDENTIFIER.match(value):
        problems.append(Problem(mark_of(file, node.start_mark), f"tree name must be an identifier, got {value!r}"))
        return None
    return value


def _text(node: yaml.Node | None, file: str, problems: list[Problem], what: str) -> str:
    if node is None or is_null(node):
        return ""
    value = plain(node, file)
    if not isinstance(value, str):
        problems.append(Problem(mark_of(file, node.start_mark), f"{what} must be text"))
        return ""
    return value


def _key_list(node: yaml.Node | None, file: str, problems: list[Problem], what: str) -> tuple[FieldSpec, ...]:
    if node is None or is_null(node):
        return ()
    if not isinstance(node, yaml.SequenceNode):
        problems.append(Problem(mark_of(file, node.start_mark), f"'{what}' must be a list of blackboard key names"))
        return ()
    out = []
    for item in node.value:
        value = plain(item, file)
        mark = mark_of(file, item.start_mark)
        if not isinstance(value, str) or not IDENTIFIER.match(value):
            problems.append(Problem(mark, f"'{what}' entries must be key names, got {value!r}"))
            continue
        out.append(FieldSpec(value, value, mark, mark))
    return tuple(out)


def _params(node: yaml.Node | None, file: str, problems: list[Problem]) -> dict[str, ParamSpec]:
    if node is None or is_null(node):
        return {}
    out = {}
    for name, knode, vnode in items(node, file, problems, "params"):
        mark = mark_of(file, knode.start_mark)
        if not PARAM_NAME.match(name):
            problems.append(Problem(mark, f"param name '{name}' must be a lower-case identifier",
                                    "UPPER_CASE names refer to constants"))
            continue
        spec = _param(name, mark, vnode, file, problems)
        if spec is not None:
            out[name] = spec
    return out


def _param(name: str, mark: SourceMark, node: yaml.Node, file: str, problems: list[Problem]) -> ParamSpec | None:
    raw: dict[str, Any] = {}
    marks: dict[str, SourceMark] = {}
    for key, knode, vnode in items(node, file, problems, f"param '{name}'"):
        if key not in PARAM_KEYS:
            message, hint = unknown("field", key, PARAM_KEYS, f"param '{name}'")
            if node.flow_style and is_null(vnode):
                # {type: float, doc: offset, m} reads 'm' as a key: the comma ended the doc.
                hint = f"a comma ends a value in {{...}}: quote a doc that holds one, doc: \"..., {key}\""
            problems.append(Problem(mark_of(file, knode.start_mark), message, hint))
            continue
        raw[key], marks[key] = plain(vnode, file), mark_of(file, vnode.start_mark)
    before = len(problems)
    ptype = raw.get("type")
    if not isinstance(ptype, str) or check_param_spec_type(ptype):
        if "type" not in raw:
            problems.append(Problem(mark, f"param '{name}' has no type", "add type: str|int|float|bool|..."))
        else:
            problems.append(Problem(marks["type"], f"param '{name}': " + check_param_spec_type(str(ptype))))
        return None
    required = raw.get("required", False)
    if not isinstance(required, bool):
        problems.append(Problem(marks["required"], f"param '{name}': required must be true or false"))
    for bound in ("min", "max"):
        if bound in raw and not (is_number(raw[bound]) and ptype in ("int", "float", "list[float]")):
            problems.append(Problem(marks[bound], f"param '{name}': {bound} must be a number on a numeric param"))
    choices = _choices(name, ptype, raw, marks, problems)
    default = _default(name, ptype, raw, marks, problems, choices)
    if required is True and default is not None:
        problems.append(Problem(marks["default"], f"param '{name}' is required and has a default",
                                "drop one: a required param has no default"))
    doc = raw.get("doc", "")
    if len(problems) > before:
        return None
    return ParamSpec(name, ptype, mark, default, required is True, doc if isinstance(doc, str) else str(doc),
                     raw.get("min"), raw.get("max"), choices)


def _choices(name: str, ptype: str, raw: dict[str, Any], marks: dict[str, SourceMark],
             problems: list[Problem]) -> tuple[Any, ...] | None:
    if "choices" not in raw:
        return None
    value = raw["choices"]
    item_type = ptype[5:-1] if ptype.startswith("list[") else ptype
    try:
        if not isinstance(value, tuple) or not value:
            raise Mismatch("must be a non-empty list")
        return tuple(coerce_param(v, item_type) for v in value)
    except Mismatch as e:
        problems.append(Problem(marks["choices"], f"param '{name}': choices {e}"))
        return None


def _default(name: str, ptype: str, raw: dict[str, Any], marks: dict[str, SourceMark],
             problems: list[Problem], choices: tuple[Any, ...] | None) -> Any:
    if raw.get("default") is None:
        return None
    value = raw["default"]
    if isinstance(value, Ref) or (isinstance(value, tuple) and any(isinstance(v, Ref) for v in value)):
        problems.append(Problem(marks["default"], f"param '{name}': a default cannot be a $reference"))
        return None
    try:
        value = coerce_param(value, ptype)
    except Mismatch as e:
        problems.append(Problem(marks["default"], f"param '{name}': default {e}"))
        return None
    why = check_range(value, raw.get("min") if is_number(raw.get("min")) else None,
                      raw.get("max") if is_number(raw.get("max")) else None, choices)
    if why:
        problems.append(Problem(marks["default"], f"param '{name}': default {why}"))
    return value
