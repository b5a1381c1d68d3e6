"""The tree language: YAML tree files -> validated spec -> py_trees.

Public functions (the runtime and the CLI call these):

* :func:`load_tree` -- load, validate and build a file into a :class:`TreeRoot`;
* :func:`validate_file` -- every problem of a file, nothing built;
* :func:`parse_cli_params` -- ``["k=v", ...]`` typed by a tree's header;
* :func:`load_spec` -- the spec only (header, nodes with source marks);
* :func:`build_tree` -- build a spec already loaded;
* :func:`render` -- unicode, ascii, dot, mermaid, svg or png.

The grammar and the checks are documented in ``docs/tree-format.md``.
"""

from __future__ import annotations

from frida_bt.trees.build import build_tree, load_spec, load_tree, new_namespace
from frida_bt.trees.render import FORMATS, render
from frida_bt.trees.root import TreeRoot
from frida_bt.trees.scope import parse_cli_params
from frida_bt.trees.spec import NodeSpec, ParamSpec, TreeSpec
from frida_bt.trees.validate import validate_file

__all__ = [
    "FORMATS", "NodeSpec", "ParamSpec", "TreeRoot", "TreeSpec", "build_tree", "load_spec", "load_tree",
    "new_namespace", "parse_cli_params", "render", "validate_file",
]
