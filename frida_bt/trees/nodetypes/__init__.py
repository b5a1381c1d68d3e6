"""The structural node types of the tree language, one module each (see :mod:`.base`).

Importing this package registers the built-in types; ``include`` is not one of
them (the loader inlines it).  Plugins register theirs through the entry-point
group ``frida_bt.node_types``.
"""

from __future__ import annotations

from frida_bt.trees.nodetypes import (  # noqa: F401 - each module registers its type
    force_failure, force_success, guard, if_else, invert, parallel, repeat, retry, selector, sequence, switch,
    timeout, try_each,
)
from frida_bt.trees.nodetypes.base import CASES, CHILDREN, NODE_TYPES, REQUIRED, NodeType, Rule

__all__ = ["CASES", "CHILDREN", "NODE_TYPES", "REQUIRED", "NodeType", "Rule", "node_type", "structural_names"]


def node_type(name: str) -> NodeType | None:
    """Return the node type called ``name``, or None (a leaf or an include)."""
    return NODE_TYPES.get(name) if name in NODE_TYPES else None


def structural_names() -> list[str]:
    """Every structural node type's name, and 'include'."""
    return [*NODE_TYPES.names(), "include"]
