"""Names a tree writes as text that must name something: failure codes and nodes.

``failure_is: {codes: [OBJECT_DISTURBD]}`` or ``{at: [top_grasp_frist]}`` would
silently never match at run time; ``validate`` reports both at the item that
is wrong, with a did-you-mean.  Codes are checked against the registry of
:mod:`frida_bt.codes` while planning; node names against every node name of
the expanded tree (includes inlined) once the whole tree is planned.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from frida_bt.codes import CODES
from frida_bt.errors import Problem
from frida_bt.registry import suggest
from frida_bt.trees.spec import FieldSpec

REFERS_CODE = "code"
REFERS_NODE = "node"


@dataclass(frozen=True)
class NodeRef:
    """A field whose items name nodes: checked after planning, against the expanded tree."""

    field: FieldSpec
    owner: str
    """The node type that holds the field, for the message ('failure_is')."""
    names: tuple[str, ...]


def _items(value: Any) -> list[tuple[int | None, str]]:
    if isinstance(value, str):
        return [(None, value)]
    return [(i, v) for i, v in enumerate(value or ()) if isinstance(v, str)]


def code_problems(f: FieldSpec, owner: str, value: Any) -> list[Problem]:
    """Return a problem for each item of ``value`` that is not a registered failure code."""
    known = CODES.names()
    out = []
    for index, code in _items(value):
        if code in known:
            continue
        guess = suggest(code, known)
        message = f"field '{f.name}' of '{owner}': unknown failure code '{code}'" + (f" ({guess})" if guess else "")
        out.append(Problem(f.item_mark(index), message, "known codes: " + ", ".join(known)
                           + " (a plugin registers its own in the entry-point group frida_bt.codes)"))
    return out


def node_ref_problems(refs: Iterable[NodeRef], node_names: set[str]) -> list[Problem]:
    """Return a problem for each referenced node name that no node of the tree has."""
    out = []
    for ref in refs:
        for index, name in _items(ref.names):
            if name in node_names:
                continue
            guess = suggest(name, node_names)
            message = (f"field '{ref.field.name}' of '{ref.owner}': no node of the tree is named '{name}'"
                       + (f" ({guess})" if guess else ""))
            out.append(Problem(ref.field.item_mark(index), message,
                               "names are matched against the last part of the failing node's path, "
                               "in the tree with its includes inlined"))
    return out
