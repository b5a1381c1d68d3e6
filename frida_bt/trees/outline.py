"""What a drawing shows: how deep, includes folded into one box, params and the keys each leaf reads and writes.

A built tree is pruned before it is drawn: below ``depth`` (the root is depth 0) a
subtree becomes one box that says how many nodes it holds, and with
``collapse_includes`` the root of every included tree becomes one box named after
its file.  The text outline (``unicode`` / ``ascii`` with any of these options)
then prints each leaf's non-default params and its ports' keys, so a golden of it
changes when a param or a wiring does, and a reader sees who writes and who reads
each blackboard key (``lift  reads ee_target  writes ee_target``).  ``dataflow``
lists every key with its writers and readers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import py_trees

from frida_bt.behaviours.base import Leaf

Behaviour = py_trees.behaviour.Behaviour


@dataclass(frozen=True)
class View:
    """Drawing options: how deep, whether includes fold, whether leaves show params and keys."""

    depth: int | None = None
    collapse_includes: bool = False
    details: bool = False

    @property
    def plain(self) -> bool:
        """Whether nothing is asked beyond py_trees' own drawing."""
        return self.depth is None and not self.collapse_includes and not self.details


class Folded(py_trees.behaviour.Behaviour):
    """A subtree drawn as one box: an included file, or what lies below the drawing's depth (never ticked)."""

    def __init__(self, node: Behaviour, note: str) -> None:
        """``note``: '[look_and_grasp.yaml]' or '(+23 nodes)'."""
        super().__init__(name=node.name)
        self.note = note
        self.folded = node

    def update(self) -> py_trees.common.Status:
        """Stay RUNNING, as the py_trees Dummy it stands in for (a drawing is never ticked)."""
        return py_trees.common.Status.RUNNING


def prune(top: Behaviour, view: View) -> Behaviour:
    """Replace, in place, every subtree the view folds by a :class:`Folded` box; return ``top``."""
    _prune(top, view, 0)
    return top


def _prune(node: Behaviour, view: View, depth: int) -> None:
    for i, child in enumerate(list(node.children)):
        note = _fold_note(child, view, depth + 1)
        if note:
            _replace(node, i, Folded(child, note))
        else:
            _prune(child, view, depth + 1)


def _fold_note(node: Behaviour, view: View, depth: int) -> str:
    if not node.children:
        return ""
    included = getattr(node, "frida_included", "")
    if view.collapse_includes and included:
        return f"[{included.rsplit('/', 1)[-1]}]"
    if view.depth is not None and depth >= view.depth:
        return f"(+{sum(1 for _ in node.iterate()) - 1} nodes)"
    return ""


def _replace(parent: Behaviour, index: int, box: Folded) -> None:
    parent.children[index] = box
    box.parent = parent
    if isinstance(parent, py_trees.decorators.Decorator):
        parent.decorated = box
    for attr in ("when", "child", "condition", "then", "otherwise"):  # frida's composites name their children
        if getattr(parent, attr, None) is box.folded:
            setattr(parent, attr, box)


# ----------------------------------------------------------------------------- text


_SYMBOLS = {"Sequence": "-", "Selector": "o", "Parallel": "/_/", "composite": "-", "decorator": "-^-",
            "leaf": "-->", "folded": "[+]"}
"""As py_trees draws them: {-} a sequence with memory, [-] a reactive one, {o} / [o] selectors."""


RUN_TAGS = {"unicode": {"SUCCESS": "✔ success", "FAILURE": "✘ failure", "RUNNING": "● running",
                        "INVALID": "– stopped", "NO": "○ no", None: "· not run"},
            "ascii": {"SUCCESS": "[S] success", "FAILURE": "[F] failure", "RUNNING": "[R] running",
                      "INVALID": "[-] stopped", "NO": "[n] no", None: "[ ] not run"}}
"""What a run did at each node, as ``render --trace`` writes it after the node's name: its last status in the
trace (INVALID: stopped by its parent; NO: a branch choice that answered no), or that it never ran."""
ANSI = {"SUCCESS": "\x1b[32m", "FAILURE": "\x1b[31m", "RUNNING": "\x1b[33m", "INVALID": "\x1b[2m",
        "NO": "\x1b[36m", None: "\x1b[2m"}
"""Terminal colours of the same: green, red, yellow, cyan for "no"; dim (faded) for stopped and never-run nodes."""
ANSI_RESET = "\x1b[0m"


def text(top: Behaviour, fmt: str, view: View, statuses: Mapping[str, str] | None = None,
         colour: bool = False) -> str:
    """Return the outline of ``top`` (``fmt``: unicode or ascii, drawn alike): one line a node, leaves
    with their params and keys when ``view.details``, folded subtrees with their file or size.

    With ``statuses`` (node path -> its last status in a run's trace) each line ends with what the run
    did there (:data:`RUN_TAGS`), and with ``colour`` the line is coloured by it (:data:`ANSI`).
    """
    symbols = _SYMBOLS
    lines: list[str] = []

    def visit(node: Behaviour, path: str, level: int) -> None:
        line = "    " * level + f"{_symbol(node, symbols)} {node.name}" + _suffix(node, view)
        if statuses is not None:
            status = statuses.get(path)
            line += f"  {RUN_TAGS[fmt][status]}"
            if colour:
                line = f"{ANSI[status]}{line}{ANSI_RESET}"
        lines.append(line)
        for child in node.children:
            visit(child, f"{path}/{child.name}", level + 1)

    visit(top, top.name, 0)
    return "\n".join(lines) + "\n"


def _symbol(node: Behaviour, symbols: dict[str, str]) -> str:
    if isinstance(node, Folded):
        return symbols["folded"]
    if isinstance(node, py_trees.composites.Parallel):
        return symbols["Parallel"]
    if isinstance(node, py_trees.composites.Composite):
        mark = symbols["Selector"] if isinstance(node, py_trees.composites.Selector) else symbols["Sequence"]
        return f"{{{mark}}}" if getattr(node, "memory", True) else f"[{mark}]"
    if isinstance(node, py_trees.decorators.Decorator):
        return symbols["decorator"]
    return symbols["leaf"]


def _suffix(node: Behaviour, view: View) -> str:
    if isinstance(node, Folded):
        return f"  {node.note}"
    if not view.details:
        return ""
    if isinstance(node, Leaf):
        parts = [leaf_params(node)] + [f"{side} {', '.join(keys)}" for side, keys in leaf_keys(node) if keys]
        return "".join(f"  {p}" for p in parts if p)
    return ""


def non_default_params(node: Behaviour) -> list[tuple[str, object]]:
    """(name, value) of each param of a leaf that differs from its default, in declaration order."""
    params = getattr(node, "params", None) if isinstance(node, Leaf) else None
    if params is None or not dataclasses.is_dataclass(params):
        return []
    return [(f.name, getattr(params, f.name)) for f in dataclasses.fields(params)
            if f.default is dataclasses.MISSING or getattr(params, f.name) != f.default]


def leaf_params(node: Leaf) -> str:
    """Every non-default param of a leaf, ``{k: v, ...}`` ('' when all are defaults)."""
    shown = [f"{name}: {_value(value)}" for name, value in non_default_params(node)]
    return "{" + ", ".join(shown) + "}" if shown else ""


def _value(value: object) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    return str(value)


def leaf_keys(node: Leaf) -> list[tuple[str, list[str]]]:
    """[('reads', keys), ('writes', keys)]: the run-level keys its ports are wired to (required ones plain,
    optional ones with '?')."""
    out = []
    for side, ports in (("reads", type(node).inputs), ("writes", type(node).outputs)):
        keys = []
        for port in ports:
            key = node.ports.key_of(port.name).rsplit("/", 1)[-1]
            keys.append(key if port.required else f"{key}?")
        out.append((side, keys))
    return out


def dataflow(top: Behaviour) -> str:
    """Return every blackboard key with the leaves that write it and those that read it, by path."""
    writers: dict[str, list[str]] = {}
    readers: dict[str, list[str]] = {}

    def visit(node: Behaviour, path: str) -> None:
        if isinstance(node, Leaf):
            for side, keys in leaf_keys(node):
                for key in keys:
                    (writers if side == "writes" else readers).setdefault(key.rstrip("?"), []).append(path)
        for child in node.children:
            visit(child, f"{path}/{child.name}")

    visit(top, top.name)
    lines = []
    for key in sorted(set(writers) | set(readers)):
        lines.append(key)
        lines += [f"    written by {p}" for p in writers.get(key, [])]
        lines += [f"    read by    {p}" for p in readers.get(key, [])]
    return "\n".join(lines) + "\n"
