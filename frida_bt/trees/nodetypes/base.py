"""What a structural node type declares: its fields, child slots, data-flow rule, builder and drawing.

Every composite and decorator of the tree language is one :class:`NodeType`
registered in :data:`NODE_TYPES`, one module each in this package (the way
BehaviorTree.CPP keeps its controls).  The loader reads a node's shape from its
slots, the planner checks its fields by their :class:`Rule`, the validator runs
its ``flow`` rule, the builder calls its ``build``, the renderer its ``label``
and the JSON Schema is generated from all of them.  A plugin adds a node type
with ``NODE_TYPES.add(NodeType(...))`` from a module named in the entry-point
group ``frida_bt.node_types``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from py_trees.common import Status

from frida_bt.blackboard.keys import LAST_FAILURE
from frida_bt.registry import Registry

REQUIRED: Any = object()

Keys = frozenset[str] | None
"""Keys certainly written; None means the outcome cannot happen."""
LF = LAST_FAILURE.name

CHILDREN = "children"
"""The slot of a list of children (composites); every other slot holds one node, except CASES."""
CASES = "cases"
"""The slot of a mapping ``label: node`` (a switch's cases): children in order, labels in ``spec.labels``."""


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


FlowFn = Callable[[Any, Any, frozenset[str]], tuple[Keys, Keys]]
"""``flow(analysis, plan_node, written) -> (keys on success, keys on failure)``; ``analysis.run(child, s)``."""
BuildFn = Callable[[Any, Any, list[Any]], Any]
"""``build(builder, plan_node, built_children) -> py_trees behaviour``; ``builder.namespace``."""


@dataclass(frozen=True)
class NodeType:
    """A structural node type."""

    name: str
    doc: str
    slots: tuple[str, ...]
    """Child slots in order: ('children',) for a composite, ('child',), ('when', 'child'), ('if', 'then', 'else')."""
    flow: FlowFn
    build: BuildFn
    fields: dict[str, Rule] = field(default_factory=dict)
    optional_slots: tuple[str, ...] = ()
    """Slots that may be left out (an if's 'else')."""
    classes: tuple[type, ...] = ()
    """The py_trees classes it builds, so a built tree is drawn by its node types."""
    label: Callable[[Any], str] | None = None
    """A built node's label in drawings (default: the type's name)."""
    check: Callable[[Any, dict[str, Any]], list[Any]] | None = None
    """``check(spec, settings) -> problems``: what its fields' Rules cannot say (a switch's case labels)."""

    @property
    def is_composite(self) -> bool:
        """Whether it takes a list of children (and may be written ``type: [child, ...]``)."""
        return self.slots == (CHILDREN,)

    @property
    def field_names(self) -> tuple[str, ...]:
        """Every field it accepts besides ``name`` and ``doc``: settings, then slots."""
        return (*self.fields, *self.slots)


NODE_TYPES: Registry[NodeType] = Registry("node type", "frida_bt.node_types")


def meet(a: Keys, b: Keys) -> Keys:
    """Keys written on both of two alternative paths."""
    if a is None:
        return b
    if b is None:
        return a
    return a & b


def in_turn(analysis: Any, p: Any, s: frozenset[str], *, go_on_success: bool) -> tuple[Keys, Keys]:
    """Data flow of children run in turn (a sequence goes on while they succeed, a selector while they fail).

    The outcome that moves on to the next child threads its key set through the children; the
    other outcome can end the node after any child, so it is the meet of those ends.  Returns
    (success set, failure set).
    """
    cur: Keys = s
    ended: Keys = None
    for c in p.children:
        ok, fail = analysis.run(c, cur)
        cur, end = (ok, fail) if go_on_success else (fail, ok)
        ended = meet(ended, end)
    return (cur, ended) if go_on_success else (ended, cur)


def union(a: Keys, b: Keys) -> Keys:
    """Keys written when both of two parallel branches completed."""
    if a is None or b is None:
        return None
    return a | b


def pass_through(analysis: Any, p: Any, s: frozenset[str]) -> tuple[Keys, Keys]:
    """The flow rule of a decorator that keeps its child's outcomes (retry, repeat)."""
    child: tuple[Keys, Keys] = analysis.run(p.children[0], s)
    return child


def tick_chosen(node: Any, child: Any) -> Iterator[Any]:
    """Tick the one ``child`` that ``node`` chose (an if's branch, a switch's case) and end with its status."""
    node.current_child = child
    yield from child.tick()
    status = child.status
    if status != Status.RUNNING:
        node.stop(status)
    node.status = status
    yield node
