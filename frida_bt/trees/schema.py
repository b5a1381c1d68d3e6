"""A JSON Schema of tree files, generated from the node types and the behaviour registry.

Editors use it to complete and check trees as they are typed (for example
the YAML language server: ``# yaml-language-server: $schema=tree.schema.json``).
It is generated, never written by hand, so it always matches the registered
leaves, their ``Params`` (types, ranges, choices, docs) and their ports.  It
checks shape and field types only; the validator remains the authority
(dataflow, includes, key types, resources).
"""

from __future__ import annotations

import types
import typing
from typing import Any

from frida_bt.behaviours.base import BEHAVIOURS, Leaf
from frida_bt.trees.header import IDENTIFIER, PARAM_NAME
from frida_bt.trees.nodetypes import CASES, CHILDREN, NODE_TYPES, REQUIRED, NodeType, Rule
from frida_bt.trees.spec import PARAM_TYPES
from frida_bt.trees.validate import register_behaviours
from frida_bt.trees.values import FieldInfo, params_fields

DIALECT = "https://json-schema.org/draft/2020-12/schema"
_REF = {"$ref": "#/$defs/ref"}
_NODE = {"$ref": "#/$defs/node"}
_COMMON = {"name": {"type": "string", "pattern": "^[^/]+$"}, "doc": {"type": "string"}}


def json_schema() -> dict[str, Any]:
    """Return the JSON Schema (draft 2020-12) of a tree file."""
    register_behaviours()
    defs: dict[str, Any] = {
        "ref": {"type": "string", "pattern": r"^\$[A-Za-z_][A-Za-z0-9_]*$",
                "description": "$param of this file, or $CONSTANT of frida_bt.constants"},
        "param": _param_schema(),
        "keys": {"type": "object", "additionalProperties": {"type": "string"}},
    }
    node_refs: list[dict[str, Any]] = []
    bare: list[str] = []
    for name, kind in NODE_TYPES.items():
        defs[name] = _one_key(name, _structural(kind))
        node_refs.append({"$ref": f"#/$defs/{name}"})
    defs["include"] = _one_key("include", {"type": "object", "required": ["tree"], "additionalProperties": False,
                                           "properties": {"tree": {"type": "string"}, "params": {"type": "object"},
                                                          "remap": {"$ref": "#/$defs/keys"},
                                                          "inherit": {"type": "boolean"}, **_COMMON}})
    node_refs.append({"$ref": "#/$defs/include"})
    for name, cls in BEHAVIOURS.items():
        fields = params_fields(cls.Params)
        defs[f"leaf.{name}"] = _one_key(name, _leaf(cls, fields), nullable=True)
        node_refs.append({"$ref": f"#/$defs/leaf.{name}"})
        if not any(f.required for f in fields.values()):
            bare.append(name)
    defs["node"] = {"anyOf": [{"enum": bare}, *node_refs]}
    return {
        "$schema": DIALECT,
        "title": "frida_bt tree file",
        "type": "object",
        "required": ["tree", "root"],
        "additionalProperties": False,
        "properties": {
            "tree": {"type": "string", "pattern": IDENTIFIER.pattern},
            "description": {"type": "string"},
            "params": {"type": "object", "propertyNames": {"pattern": PARAM_NAME.pattern},
                       "additionalProperties": {"$ref": "#/$defs/param"}},
            "inputs": {"type": "array", "items": {"type": "string"}},
            "outputs": {"type": "array", "items": {"type": "string"}},
            "root": _NODE,
        },
        "$defs": defs,
    }


def _one_key(name: str, value: dict[str, Any], *, nullable: bool = False) -> dict[str, Any]:
    body = {"anyOf": [{"type": "null"}, value]} if nullable else value
    return {"type": "object", "required": [name], "additionalProperties": False, "properties": {name: body}}


def _param_schema() -> dict[str, Any]:
    return {"type": "object", "required": ["type"], "additionalProperties": False, "properties": {
        "type": {"enum": list(PARAM_TYPES)}, "default": {}, "required": {"type": "boolean"},
        "doc": {"type": "string"}, "min": {"type": "number"}, "max": {"type": "number"}, "choices": {"type": "array"},
    }}


def _structural(kind: NodeType) -> dict[str, Any]:
    props: dict[str, Any] = dict(_COMMON)
    required = [f for f, r in kind.fields.items() if r.default is REQUIRED]
    for field, rule in kind.fields.items():
        props[field] = {"anyOf": [_rule_type(rule), _REF]}
    if kind.is_composite:
        props[CHILDREN] = {"type": "array", "minItems": 1, "items": _NODE}
        mapping = {"type": "object", "required": [CHILDREN, *required], "additionalProperties": False,
                   "properties": props}
        return {"anyOf": [props[CHILDREN], mapping]}
    for slot in kind.slots:
        props[slot] = {"type": "object", "minProperties": 1, "additionalProperties": _NODE} if slot == CASES else _NODE
    slots = [s for s in kind.slots if s not in kind.optional_slots]
    return {"type": "object", "required": [*slots, *required], "additionalProperties": False, "properties": props}


def _rule_type(rule: Rule) -> dict[str, Any]:
    out = _type(rule.type)
    if rule.choices:
        out["enum"] = list(rule.choices)
    if rule.min is not None:
        out["minimum"] = rule.min
    if rule.positive:
        out["exclusiveMinimum"] = 0
    return out


def _leaf(cls: type[Leaf], fields: dict[str, FieldInfo]) -> dict[str, Any]:
    props: dict[str, Any] = dict(_COMMON)
    for f in fields.values():
        schema = _type(f.annotation)
        _bounds(schema, f)
        if f.doc:
            schema["description"] = f.doc
        props[f.name] = {"anyOf": [schema, _REF]}
    props["inputs"] = _ports(cls.inputs)
    props["outputs"] = _ports(cls.outputs)
    return {"type": "object", "additionalProperties": False, "properties": props,
            "required": [f.name for f in fields.values() if f.required], "description": (cls.__doc__ or "").strip()}


def _ports(ports: tuple[Any, ...]) -> dict[str, Any]:
    return {"type": "object", "additionalProperties": False,
            "properties": {p.name: {"type": "string", "description": f"{p.key.type_name} (default key '{p.key.name}')"}
                           for p in ports}}


def _bounds(schema: dict[str, Any], f: FieldInfo) -> None:
    target = schema.get("items", schema)  # a list field's bounds apply to each item
    if f.choices is not None:
        target["enum"] = list(f.choices)
    if f.min is not None:
        target["minimum"] = f.min
    if f.max is not None:
        target["maximum"] = f.max


def _type(tp: Any) -> dict[str, Any]:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is bool:
        return {"type": "boolean"}
    simple = {str: "string", int: "integer", float: "number"}
    if tp in simple:
        return {"type": simple[tp]}
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return {"type": "array", "items": _type(args[0])}
        return {"type": "array", "prefixItems": [_type(a) for a in args], "minItems": len(args),
                "maxItems": len(args)} if args else {"type": "array"}
    if origin in (typing.Union, types.UnionType):
        return {"anyOf": [{"type": "null"} if a is type(None) else _type(a) for a in args]}
    if origin is typing.Literal:
        return {"enum": list(args)}
    return {}


if __name__ == "__main__":  # python -m frida_bt.trees.schema > tree.schema.json
    import json
    import sys

    json.dump(json_schema(), sys.stdout, indent=1, sort_keys=True)
    sys.stdout.write("\n")
