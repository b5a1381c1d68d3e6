"""YAML node -> :class:`NodeSpec`: the grammar's shape, stable names, includes.

A node is a one-key mapping ``{type: fields}`` or a bare string for a leaf
without params.  A node type's slots say what it takes (:mod:`nodetypes`):
composites ``children`` (or the list directly), decorators one ``child``, a
guard ``when`` and ``child``, an if ``if``, ``then`` and maybe ``else``; an
include takes its ``tree``.
Unnamed nodes are named after their type (an include after the tree it
includes), de-duplicated among siblings with ``_2``, ``_3``: names never
depend on anything but the file, so renders and traces snapshot cleanly.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import yaml

from frida_bt.errors import Problem, SourceMark
from frida_bt.trees.header import is_null, items
from frida_bt.trees.nodetypes import CASES, CHILDREN, NodeType, node_type
from frida_bt.trees.spec import INCLUDE, LEAF_WIRING, FieldSpec, NodeSpec, TreeSpec
from frida_bt.trees.yamlsrc import mark_of, plain

IncludeFn = Callable[[str, SourceMark], "TreeSpec | None"]


class NodeReader:
    """Reads the nodes of one file, tracking its explicit names."""

    def __init__(self, file: str, problems: list[Problem], include: IncludeFn) -> None:
        """``include(rel, mark)`` loads an included file or records why not."""
        self.file = file
        self.problems = problems
        self._include = include
        self._names: dict[str, SourceMark] = {}

    def root(self, node: yaml.Node, mark: SourceMark) -> NodeSpec | None:
        """Read the tree's one root node."""
        if isinstance(node, yaml.SequenceNode):
            self._problem(mark, "root must be exactly one node, not a list",
                          "wrap the nodes in a 'sequence:' (or another composite)")
            return None
        return self.node(node)

    def node(self, node: yaml.Node) -> NodeSpec | None:
        """Read any node; None after recording a problem."""
        mark = mark_of(self.file, node.start_mark)
        if isinstance(node, yaml.ScalarNode):
            value = plain(node, self.file)
            if isinstance(value, str) and value:
                return self._build(value, mark, None)
            self._problem(mark, f"expected a node (a behaviour name or a one-key mapping), got {value!r}")
            return None
        if isinstance(node, yaml.SequenceNode):
            self._problem(mark, "expected a node, got a list",
                          "children go under a composite: 'sequence: [...]'")
            return None
        entries = items(node, self.file, self.problems, "a node")
        if len(entries) != 1:
            keys = ", ".join(k for k, _, _ in entries)
            self._problem(mark, f"a node is a mapping with exactly one key (its type); found {len(entries)}"
                          + (f": {keys}" if keys else ""),
                          "indent the node's fields under its type")
            return None
        ntype, knode, value = entries[0]
        return self._build(ntype, mark_of(self.file, knode.start_mark), value)

    # ------------------------------------------------------------------ one node
    def _build(self, ntype: str, mark: SourceMark, value: yaml.Node | None) -> NodeSpec | None:
        kind = node_type(ntype)
        entries = self._entries(ntype, kind, mark, value)
        if entries is None:
            return None
        name, explicit = ntype, False
        fields: dict[str, FieldSpec] = {}
        wiring: dict[str, dict[str, FieldSpec]] = {"inputs": {}, "outputs": {}}
        slots: dict[str, Any] = {}
        for key, knode, vnode in entries:
            kmark = mark_of(self.file, knode.start_mark) if knode is not None else mark
            if key == "name":
                given = self._name(vnode)
                if given is not None:
                    name, explicit = given, True
            elif key == "doc":
                continue  # for readers of the file; nothing checks it
            elif kind is not None and key in kind.slots:
                slots[key] = self._slot(key, vnode)
            elif key in LEAF_WIRING and kind is None and ntype != INCLUDE:
                wiring[key] = self._mapping_of_names(vnode, f"'{key}' of '{ntype}'")
            elif ntype == INCLUDE and key in ("params", "remap"):
                fields[key] = FieldSpec(key, self._include_map(key, vnode), mark_of(self.file, vnode.start_mark), kmark)
            else:
                items = (tuple(mark_of(self.file, n.start_mark) for n in vnode.value)
                         if isinstance(vnode, yaml.SequenceNode) else ())
                value = plain(vnode, self.file)
                fields[key] = FieldSpec(key, value, mark_of(self.file, vnode.start_mark), kmark, items)
        children = self._children(ntype, kind, mark, slots)
        if children is None:
            return None
        labels = slots.get(CASES, ((), ()))[1] if CASES in slots and slots[CASES] is not None else ()
        spec = NodeSpec(ntype, name, fields, children, mark, explicit, wiring["inputs"], wiring["outputs"],
                        labels=labels)
        if ntype == INCLUDE:
            return self._resolve_include(spec)
        return spec

    def _entries(self, ntype: str, kind: NodeType | None, mark: SourceMark,
                 value: yaml.Node | None) -> list[tuple[str, yaml.Node | None, yaml.Node]] | None:
        composite = kind is not None and kind.is_composite
        if value is None or is_null(value):
            return []
        if composite and isinstance(value, yaml.SequenceNode):
            return [(CHILDREN, None, value)]
        if isinstance(value, yaml.MappingNode):
            return items(value, self.file, self.problems, f"'{ntype}'")
        shape = "a list of children or a mapping" if composite else "a mapping of fields"
        self._problem(mark_of(self.file, value.start_mark), f"the value of '{ntype}' must be {shape}",
                      f"write '{ntype}: {{field: value}}'" if not composite else "")
        return None

    def _children(self, ntype: str, kind: NodeType | None, mark: SourceMark,
                  slots: dict[str, Any]) -> tuple[NodeSpec, ...] | None:
        if kind is None:
            return ()
        if kind.is_composite:
            if CHILDREN not in slots:
                self._problem(mark, f"'{ntype}' needs children", f"write '{ntype}: [node, ...]'")
                return None
            kids = slots[CHILDREN]
            return None if kids is None else self._named(kids)
        wanted = [w for w in kind.slots if w not in kind.optional_slots or w in slots]
        missing = [w for w in wanted if w not in slots]
        for w in missing:
            self._problem(mark, f"'{ntype}' needs a '{w}:' node")
        got = [slots.get(w) for w in wanted]
        if missing or any(g is None for g in got):
            return None
        flat: list[NodeSpec] = []
        for slot, value in zip(wanted, got):
            assert value is not None  # a missing slot returned above
            flat.extend(value[0] if slot == CASES else (value,))
        return self._named(tuple(flat))

    def _slot(self, key: str, vnode: yaml.Node) -> Any:
        if key == CASES:
            return self._cases(vnode)
        if key != CHILDREN:
            return self.node(vnode)
        if not isinstance(vnode, yaml.SequenceNode):
            self._problem(mark_of(self.file, vnode.start_mark), "'children' must be a list of nodes")
            return None
        if not vnode.value:
            self._problem(mark_of(self.file, vnode.start_mark), "a composite needs at least one child")
            return None
        # A bad child is dropped (its problem is recorded) so that its siblings are still checked.
        kids = [self.node(n) for n in vnode.value]
        return tuple(k for k in kids if k is not None)

    def _cases(self, vnode: yaml.Node) -> tuple[tuple[NodeSpec, ...], tuple[FieldSpec, ...]] | None:
        """Read ``{label: node, ...}``: the case nodes and their labels, in file order."""
        entries = items(vnode, self.file, self.problems, "'cases'")
        if not entries:
            if isinstance(vnode, yaml.MappingNode):
                self._problem(mark_of(self.file, vnode.start_mark), "'cases' needs at least one 'label: node'")
            return None
        nodes, labels = [], []
        for label, knode, value in entries:
            case = self.node(value)
            if case is None:
                continue
            kmark = mark_of(self.file, knode.start_mark)
            nodes.append(case)
            labels.append(FieldSpec("case", label, kmark, kmark))
        return tuple(nodes), tuple(labels)

    def _named(self, kids: tuple[NodeSpec, ...]) -> tuple[NodeSpec, ...]:
        taken = {k.name for k in kids if k.explicit_name}
        # The next suffix to try per base name: counting up from 1 for every sibling made
        # 10,000 same-typed siblings quadratic (81 s to validate).
        next_n: dict[str, int] = {}
        out = []
        for kid in kids:
            if kid.explicit_name:
                out.append(kid)
                continue
            name, n = kid.name, next_n.get(kid.name, 1)
            if n > 1:
                name = f"{kid.name}_{n}"
            while name in taken:
                n += 1
                name = f"{kid.name}_{n}"
            next_n[kid.name] = n + 1
            taken.add(name)
            out.append(kid if name == kid.name else _renamed(kid, name))
        return tuple(out)

    # ------------------------------------------------------------------ fields
    def _name(self, vnode: yaml.Node) -> str | None:
        value = plain(vnode, self.file)
        mark = mark_of(self.file, vnode.start_mark)
        if not isinstance(value, str) or not value.strip() or "/" in value:
            self._problem(mark, f"a node name must be non-empty text without '/', got {value!r}")
            return None
        if value in self._names:
            self._problem(mark, f"duplicate node name '{value}' (first at {self._names[value]})",
                          "names are unique within a file")
        else:
            self._names[value] = mark
        return value

    def _mapping_of_names(self, vnode: yaml.Node, what: str) -> dict[str, FieldSpec]:
        out = {}
        for key, knode, v in items(vnode, self.file, self.problems, what):
            value = plain(v, self.file)
            mark = mark_of(self.file, v.start_mark)
            if not isinstance(value, str) or not value:
                self._problem(mark, f"{what}: '{key}' must name a blackboard key, got {value!r}")
                continue
            out[key] = FieldSpec(key, value, mark, mark_of(self.file, knode.start_mark))
        return out

    def _include_map(self, key: str, vnode: yaml.Node) -> dict[str, FieldSpec]:
        if key == "remap":
            return self._mapping_of_names(vnode, "'remap' of 'include'")
        out = {}
        for name, knode, v in items(vnode, self.file, self.problems, "'params' of 'include'"):
            out[name] = FieldSpec(name, plain(v, self.file), mark_of(self.file, v.start_mark),
                                  mark_of(self.file, knode.start_mark))
        return out

    def _resolve_include(self, spec: NodeSpec) -> NodeSpec | None:
        tree = spec.fields.get("tree")
        if tree is None:
            self._problem(spec.mark, "'include' needs 'tree: <file>'")
            return None
        if not isinstance(tree.value, str):
            self._problem(tree.mark, f"include 'tree' must be a file name, got {tree.value!r}")
            return None
        included = self._include(tree.value, tree.mark)
        if included is None:
            return None
        name = spec.name if spec.explicit_name else included.name
        return dataclasses.replace(spec, name=name, children=(included.root,), included=included)

    def _problem(self, mark: SourceMark, message: str, hint: str = "") -> None:
        self.problems.append(Problem(mark, message, hint))


def _renamed(spec: NodeSpec, name: str) -> NodeSpec:
    return dataclasses.replace(spec, name=name)
