"""Render a tree as text (unicode, ascii), Graphviz (dot, svg, png) or Mermaid.

Renders are deterministic: node names come from the file, never UUIDs, and
py_trees' terminal-dependent symbol choice is pinned, so a render is a
snapshot.  The Mermaid form follows the seed's diagrams: a ``flowchart TD``
whose node ids are the node paths, composites as hexagons, decorators as
parallelograms, actions as boxes and conditions as stadiums, each leaf
labelled with its behaviour and its non-default params.
"""

from __future__ import annotations

import re
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import py_trees

from frida_bt.behaviours.base import BEHAVIOURS, Condition
from frida_bt.errors import UsageError
from frida_bt.trees.build import build_tree, load_spec
from frida_bt.trees.decorators import Guard
from frida_bt.trees.nodetypes import CASES, NODE_TYPES, NodeType
from frida_bt.trees.outline import Folded, View, dataflow, non_default_params, prune
from frida_bt.trees.outline import text as outline_text
from frida_bt.trees.root import TreeRoot
from frida_bt.trees.spec import TreeSpec

FORMATS = ("unicode", "ascii", "dot", "mermaid", "svg", "png", "dataflow")
Behaviour = py_trees.behaviour.Behaviour

_COMPOSITE_SYMBOL = {"Sequence": "→", "Selector": "?", "Parallel": "⇉", "Guard": "⛨", "IfThenElse": "if"}
_STYLES = (
    "classDef composite fill:#1e88e5,color:#fff,stroke:#0d47a1",
    "classDef decorator fill:#eceff1,color:#000,stroke:#607d8b",
    "classDef action fill:#43a047,color:#fff,stroke:#1b5e20",
    "classDef condition fill:#fb8c00,color:#fff,stroke:#e65100",
)


TRACE_FORMATS = ("unicode", "ascii", "dot", "svg", "png")
"""The formats that can draw a run's path through the tree (``statuses``)."""


def render(root: TreeRoot | Behaviour | Path | str, fmt: str, *,
           search_path: Sequence[Path | str] = (), view: View = View(),
           statuses: Mapping[str, str] | None = None, colour: bool = False) -> str | bytes:
    """Return ``root`` rendered as ``fmt`` (one of FORMATS); svg and png are bytes.

    ``statuses`` (node path -> the node's last status in a run, :mod:`frida_bt.executed`) draws the
    run's path: each node in its status's colour, the nodes it never reached faded (``TRACE_FORMATS``
    only); ``colour`` adds terminal colours to a text render.

    ``root`` may be a tree file: it is loaded with :func:`placeholder_params`
    for the required params it has no value for (TreeConfigError on problems).
    ``view`` folds subtrees (depth, includes) and adds params and keys to the text
    outline (:mod:`frida_bt.trees.outline`); folding needs a file, since it reshapes
    the built tree it draws.  ``dataflow`` lists each key's writers and readers.
    """
    if isinstance(root, (str, Path)):
        root = load_for_render(root, search_path=search_path)
    elif view.depth is not None or view.collapse_includes:
        raise UsageError("depth and collapse_includes need a tree file (they reshape the tree they draw)")
    name = root.spec.name if isinstance(root, TreeRoot) else root.name
    top = prune(root.decorated if isinstance(root, TreeRoot) else root, view)
    if statuses is not None and fmt not in TRACE_FORMATS:
        raise UsageError(f"--format {fmt} cannot draw a run's path; use one of {', '.join(TRACE_FORMATS)}")
    if fmt == "dataflow":
        return dataflow(top)
    if fmt in ("unicode", "ascii") and (statuses is not None or not view.plain):
        return outline_text(top, fmt, view, statuses, colour)
    if fmt == "unicode":
        return py_trees.display.unicode_tree(top)
    if fmt == "ascii":
        return py_trees.display.ascii_tree(top)
    if fmt == "mermaid":
        return mermaid(top)
    if fmt in ("dot", "svg", "png"):
        graph = _dot_graph(top, name, statuses)
        if fmt == "dot":
            text: str = graph.to_string()
            return text
        if shutil.which("dot") is None:
            raise UsageError(f"rendering {fmt} needs Graphviz's 'dot' program, which is not installed "
                             "(hint: apt-get install graphviz)")
        image: bytes = graph.create(prog="dot", format=fmt)
        return image
    raise UsageError(f"unknown render format '{fmt}'; use one of {', '.join(FORMATS)}")


def placeholder_params(spec: TreeSpec) -> dict[str, Any]:
    """Return stand-in values of the required params, so that a tree renders without them.

    A str param shows as ``$name``; numbers take their minimum (or 0), choices their first.
    """
    out: dict[str, Any] = {}
    for p in spec.params.values():
        if not p.required:
            continue
        item = p.type[5:-1] if p.type.startswith("list[") else p.type
        if p.choices:
            value: Any = p.choices[0]
        elif item == "str":
            value = f"${p.name}"
        elif item == "bool":
            value = False
        else:
            value = p.min if p.min is not None else 0
            value = float(value) if item == "float" else int(value)
        out[p.name] = (value,) if p.type.startswith("list[") else value
    return out


def load_for_render(path: Path | str, *, search_path: Sequence[Path | str] = ()) -> TreeRoot:
    """Load a tree file for drawing: required params get placeholders."""
    spec = load_spec(path, search_path=search_path)
    return build_tree(spec, placeholder_params(spec), namespace=f"/frida/render/{spec.name}")


_DOT_STYLE = {
    "composite": {"shape": "box", "style": "filled", "fillcolor": "#1e88e5", "fontcolor": "white"},
    "decorator": {"shape": "box", "style": "rounded,filled", "fillcolor": "#eceff1"},
    "action": {"shape": "box", "style": "filled", "fillcolor": "#c8e6c9"},
    "condition": {"shape": "ellipse", "style": "filled", "fillcolor": "#ffe0b2"},
    "folded": {"shape": "box3d", "style": "filled", "fillcolor": "#fff9c4"},
}


_DOT_RUN = {"SUCCESS": {"fillcolor": "#66bb6a", "fontcolor": "black"},
            "FAILURE": {"fillcolor": "#e53935", "fontcolor": "white"},
            "RUNNING": {"fillcolor": "#ffca28", "fontcolor": "black"},
            "INVALID": {"fillcolor": "#b0bec5", "fontcolor": "black"},
            "NO": {"fillcolor": "#ffe0b2", "fontcolor": "black"},
            None: {"fillcolor": "#f7f7f7", "fontcolor": "#b8b8b8", "color": "#d8d8d8"}}
"""A run's path: a node's fill by its last status (INVALID: stopped by its parent; NO: a branch choice
that answered no, :mod:`frida_bt.executed`); never run: faded."""
_DOT_RUN_WORD = {"SUCCESS": "success", "FAILURE": "failure", "RUNNING": "running", "INVALID": "stopped", "NO": "no"}


def _dot_graph(top: Behaviour, name: str, statuses: Mapping[str, str] | None = None) -> Any:
    """A Graphviz graph whose node ids are node paths (no '*' suffixes for repeated names) and whose
    labels are plain words (a PNG has no glyph for py_trees' composite symbols); with ``statuses``,
    coloured by a run's path (``_DOT_RUN``)."""
    import pydot

    graph = pydot.Dot(_ident(name) or "tree", graph_type="digraph", ordering="out", rankdir="TB",
                      fontname="Helvetica", nodesep="0.12", ranksep="0.3")
    graph.set_node_defaults(fontname="Helvetica", fontsize="10", margin="0.05,0.03")
    ids: dict[str, str] = {}

    def visit(node: Behaviour, path: str, node_id: str) -> None:
        kind = "folded" if isinstance(node, Folded) else _kind(node)[0]
        label = _label(node, words=True).replace("<br/>", "\\n").replace('"', "'")
        style = dict(_DOT_STYLE[kind])
        if statuses is not None:
            status = statuses.get(path)
            style.update(_DOT_RUN[status])
            label += f"\\n({_DOT_RUN_WORD[status]})" if status else ""
        graph.add_node(pydot.Node(f'"{node_id}"', None, label=f'"{label}"', **style))
        slots = _slot_names(node)
        for i, child in enumerate(node.children):
            child_path = f"{path}/{child.name}"
            child_id = _unique_id(_ident(child_path), ids, child_path)
            edge = pydot.Edge(f'"{node_id}"', f'"{child_id}"')
            if statuses is not None and child_path not in statuses:
                edge.set("color", _DOT_RUN[None]["color"])
            if i < len(slots):
                edge.set("label", slots[i])
            graph.add_edge(edge)
            visit(child, child_path, child_id)

    visit(top, top.name, _unique_id(_ident(top.name), ids, top.name))
    return graph


# ----------------------------------------------------------------------------- mermaid


def mermaid(top: Behaviour) -> str:
    """Return a Mermaid ``flowchart TD`` of the tree under ``top``."""
    lines = ["flowchart TD"]
    edges: list[str] = []
    classes: dict[str, list[str]] = {}
    ids: dict[str, str] = {}

    def visit(node: Behaviour, path: str, node_id: str) -> None:
        kind, shape = _kind(node)
        lines.append(f"    {node_id}{shape[0]}\"{_escape(_label(node))}\"{shape[1]}")
        classes.setdefault(kind, []).append(node_id)
        for i, child in enumerate(node.children):
            child_path = f"{path}/{child.name}"
            child_id = _unique_id(_ident(child_path), ids, child_path)
            slots = _slot_names(node)
            edge = f"-->|{slots[i]}|" if i < len(slots) else "-->"
            edges.append(f"    {node_id} {edge} {child_id}")
            visit(child, child_path, child_id)

    visit(top, top.name, _unique_id(_ident(top.name), ids, top.name))
    lines += edges
    lines += [f"    {s}" for s in _STYLES]
    lines += [f"    class {','.join(members)} {kind}" for kind, members in classes.items()]
    return "\n".join(lines) + "\n"


def _kind(node: Behaviour) -> tuple[str, tuple[str, str]]:
    if isinstance(node, (py_trees.composites.Composite)):
        return "composite", ("{{", "}}")
    if isinstance(node, py_trees.decorators.Decorator):
        return "decorator", ("[/", "/]")
    if isinstance(node, Condition):
        return "condition", ("([", "])")
    return "action", ("[", "]")


_COMPOSITE_WORD = {"Sequence": "sequence", "Selector": "selector", "Parallel": "parallel", "Guard": "guard",
                   "IfThenElse": "if"}


def _label(node: Behaviour, *, words: bool = False) -> str:
    cls = type(node).__name__
    if isinstance(node, Folded):
        return f"{node.name}<br/>{node.note}"
    kind = node_type_of(node)
    if isinstance(node, py_trees.composites.Composite) and kind is not None and kind.label is not None:
        return f"{kind.label(node)}: {node.name}"  # a composite type that says more than its name (switch)
    if isinstance(node, py_trees.composites.Composite) and words:
        return f"{_COMPOSITE_WORD.get(cls, cls)}: {node.name}"
    if isinstance(node, py_trees.composites.Composite):
        memory = getattr(node, "memory", None)
        extra = "" if memory is not False or isinstance(node, Guard) else "<br/>reactive"
        if isinstance(node, py_trees.composites.Parallel):
            policy = "one" if isinstance(node.policy, py_trees.common.ParallelPolicy.SuccessOnOne) else "all"
            extra = f"<br/>policy: {policy}"
        return f"{_COMPOSITE_SYMBOL.get(cls, cls)} {node.name}{extra}"
    if isinstance(node, py_trees.decorators.Decorator):
        detail = _decorator_detail(node)
        return detail if detail.split(" ")[0] == node.name else f"{node.name}<br/>{detail}"
    leaf = _behaviour_name(node)
    params = _key_params(node, sep="<br/>" if words else ", ")
    head = node.name if node.name == leaf else f"{node.name}<br/>{leaf}"
    return head + (f"<br/>{params}" if params else "")


def _decorator_detail(node: Behaviour) -> str:
    kind = node_type_of(node)
    if kind is None:
        return type(node).__name__
    return kind.label(node) if kind.label is not None else kind.name


def node_type_of(node: Behaviour) -> NodeType | None:
    """Return the node type that builds ``node``'s class (None for a leaf)."""
    for _, kind in NODE_TYPES.items():
        if type(node) in kind.classes:
            return kind
    return None


def _slot_names(node: Behaviour) -> tuple[str, ...]:
    """The slot each child of ``node`` fills, for edge labels: ('when', 'child'), ('if', 'then', 'else')."""
    kind = node_type_of(node)
    if kind is not None and CASES in kind.slots:  # a switch: its case labels, then 'default'
        return (*getattr(node, "labels", ()), "default")
    return () if kind is None or kind.is_composite or len(kind.slots) < 2 else kind.slots


def _behaviour_name(node: Behaviour) -> str:
    for name, cls in BEHAVIOURS.items():
        if cls is type(node):
            return name
    return type(node).__name__


def _key_params(node: Behaviour, sep: str = ", ") -> str:
    """The first three non-default params, each cut to 24 characters (a box label, not a listing)."""
    shown = []
    for name, value in non_default_params(node):
        text = value if isinstance(value, str) and value else repr(value)
        shown.append(f"{name}: {text if len(text) <= 24 else text[:21] + '...'}")
    return sep.join(shown[:3]) + (f"{sep}..." if len(shown) > 3 else "")


def _ident(text: str) -> str:
    ident = re.sub(r"[^A-Za-z0-9_]", "_", text)
    # Mermaid reserves 'end' and ids must not start with a digit.
    return f"n_{ident}" if ident.lower() == "end" or ident[:1].isdigit() else ident


def _unique_id(base: str, ids: dict[str, str], path: str) -> str:
    candidate, n = base, 1
    while candidate in ids.values():
        n += 1
        candidate = f"{base}_{n}"
    ids[path] = candidate
    return candidate


def _escape(text: str) -> str:
    return text.replace('"', "#quot;")
