"""The tree spec: what a tree file says, with the place it says it.

The loader turns YAML into these frozen values; the validator reads them
without building anything; the builder turns them into py_trees nodes.  Every
node and field keeps its :class:`SourceMark` so each problem can be reported
as ``trees/pick.yaml:14:9: ...``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from frida_bt.errors import SourceMark

PARAM_TYPES = ("str", "int", "float", "bool", "list[str]", "list[float]")
"""The types a tree param may declare."""

INCLUDE = "include"
INCLUDE_FIELDS = ("tree", "params", "remap", "inherit")
"""The fields of an include besides ``name`` and ``doc`` (composites and decorators are node types:
:mod:`frida_bt.trees.nodetypes`)."""

COMMON_FIELDS = ("name", "doc")
"""Fields every node may carry."""

LEAF_WIRING = ("inputs", "outputs")
"""Fields a leaf accepts besides its Params fields: port -> key rewiring."""


@dataclass(frozen=True)
class Ref:
    """A ``$name`` reference to a tree param (lower case) or a constant (UPPER_CASE)."""

    name: str
    mark: SourceMark

    @property
    def is_constant(self) -> bool:
        """Whether it names a constant of ``frida_bt.constants``."""
        return self.name[:1].isupper()


@dataclass(frozen=True)
class FieldSpec:
    """One ``key: value`` of a node: the plain value (lists are tuples; may hold Refs)."""

    name: str
    value: Any
    mark: SourceMark
    """Where the value starts (what a bad value's problem points at)."""
    key_mark: SourceMark
    """Where the key starts (what an unknown field's problem points at)."""
    items: tuple[SourceMark, ...] = ()
    """Where each item starts, when the value is a list (what a bad item's problem points at)."""

    def item_mark(self, index: int | None) -> SourceMark:
        """Return the mark of list item ``index``, or of the whole value."""
        if index is not None and 0 <= index < len(self.items):
            return self.items[index]
        return self.mark


@dataclass(frozen=True)
class NodeSpec:
    """One node of the tree.

    ``children`` are the node's children in the order of its type's slots (a
    composite's list, a decorator's one child, a guard's ``(when, child)``, an
    if's ``(if, then[, else])``); a resolved ``include`` has the included
    tree's root as its one child and the included header in ``included``.
    ``fields`` are the node's own fields (a leaf's Params, a decorator's
    settings); ``inputs``/``outputs`` rewire a leaf's ports to keys.
    """

    type: str
    name: str
    fields: dict[str, FieldSpec]
    children: tuple[NodeSpec, ...]
    mark: SourceMark
    explicit_name: bool = False
    inputs: dict[str, FieldSpec] = field(default_factory=dict)
    outputs: dict[str, FieldSpec] = field(default_factory=dict)
    included: TreeSpec | None = None
    labels: tuple[FieldSpec, ...] = ()
    """A switch's case labels, one per case child in order (the value is the label text)."""

    def value(self, name: str, default: Any = None) -> Any:
        """Return the raw value of field ``name`` (maybe a Ref), or ``default``."""
        f = self.fields.get(name)
        return default if f is None else f.value

    def field_mark(self, name: str) -> SourceMark:
        """Return the mark of field ``name``'s value, or of the node when absent."""
        f = self.fields.get(name)
        return self.mark if f is None else f.mark

    @property
    def is_leaf(self) -> bool:
        """Whether this node is a registered behaviour (not a node type, not an include)."""
        return not is_structural(self.type)


@dataclass(frozen=True)
class ParamSpec:
    """A typed tree param from the header."""

    name: str
    type: str
    mark: SourceMark
    default: Any = None
    required: bool = False
    doc: str = ""
    min: float | None = None
    max: float | None = None
    choices: tuple[Any, ...] | None = None

    @property
    def has_default(self) -> bool:
        """Whether the header gives a default (None means none)."""
        return self.default is not None

    def describe(self) -> str:
        """Return ``name: type [= default]`` for help and error hints."""
        text = f"{self.name}: {self.type}"
        if self.required:
            text += " (required)"
        elif self.has_default:
            text += f" = {self.default!r}"
        return text


@dataclass(frozen=True)
class TreeSpec:
    """A whole tree file: header and root, with includes resolved."""

    name: str
    path: str
    """The file as reported in marks."""
    description: str
    params: dict[str, ParamSpec]
    inputs: tuple[FieldSpec, ...]
    outputs: tuple[FieldSpec, ...]
    root: NodeSpec
    mark: SourceMark

    @property
    def input_keys(self) -> tuple[str, ...]:
        """Names of the keys the caller provides."""
        return tuple(f.value for f in self.inputs)

    @property
    def output_keys(self) -> tuple[str, ...]:
        """Names of the keys returned as outputs."""
        return tuple(f.value for f in self.outputs)


def walk(node: NodeSpec) -> list[NodeSpec]:
    """Return ``node`` and its descendants depth-first, in file order."""
    out = [node]
    for child in node.children:
        out.extend(walk(child))
    return out


def is_structural(node_type: str) -> bool:
    """Whether ``node_type`` is an include or a registered node type (else it names a behaviour)."""
    from frida_bt.trees.nodetypes import NODE_TYPES  # the types build py_trees nodes: imported when first asked

    return node_type == INCLUDE or node_type in NODE_TYPES
