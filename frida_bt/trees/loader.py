"""YAML tree files -> :class:`TreeSpec`, with marks, names and includes resolved.

The loader knows the grammar's *shape* (which node types take children, a
child, or fields) but not the behaviour registry: whether ``detcet`` is a
behaviour, and whether its fields fit its Params, is the validator's job.
Problems are collected, never raised one by one; :func:`load_spec_problems`
returns the spec (possibly partial) and every problem found.

An include resolves relative to the file that includes it first, then in
the extra directories of the search path (``-I DIR``, ``search_path=``),
then in the top-level file's directory; ``frida:<file>`` names a packaged
tree (:mod:`frida_bt.trees.paths`).  Absolute paths, ``..`` and symlinks
leading out of a search directory are errors, and so is a cycle, reported
with its chain.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from pathlib import Path, PurePosixPath, PureWindowsPath

import yaml

from frida_bt.errors import Problem, SourceMark
from frida_bt.trees.header import read_header
from frida_bt.trees.nodes import NodeReader
from frida_bt.trees.paths import PACKAGED_PREFIX, is_packaged, packaged_dir, search_dirs, tree_file
from frida_bt.trees.spec import TreeSpec
from frida_bt.trees.yamlsrc import YamlRejected, compose, mark_of


class Loader:
    """Loads one top-level tree file and everything it includes."""

    def __init__(self, top: Path | str, search_path: Sequence[Path | str] = ()) -> None:
        """Search includes beside the including file, then in ``search_path``, then in ``top``'s directory."""
        self.shown_top = str(top)
        self.top = tree_file(top)
        self.dirs = [*search_dirs(search_path), self.top.parent]
        self.problems: list[Problem] = []
        self._stack: list[tuple[Path, str, Path]] = []
        """The files being loaded: (real path, as shown in marks, directory as found)."""
        self._cache: dict[Path, TreeSpec | None] = {}

    def load(self) -> TreeSpec | None:
        """Load the top-level file; problems accumulate in ``self.problems``."""
        return self.load_file(self.top, self.shown_top)

    def load_file(self, path: Path, shown: str) -> TreeSpec | None:
        """Load one file shown as ``shown`` in marks (an include is memoised by its real path)."""
        real = path.resolve()
        if real in self._cache:
            return self._cache[real]
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            self.problems.append(Problem(SourceMark(shown), f"cannot read tree file: {e.__class__.__name__}: {e}"))
            return None
        self._stack.append((real, shown, path.parent))
        try:
            spec = self.load_text(text, shown)
        finally:
            self._stack.pop()
        self._cache[real] = spec
        return spec

    def load_text(self, text: str, shown: str) -> TreeSpec | None:
        """Parse tree text as if it came from file ``shown``."""
        try:
            doc = compose(text, shown)
        except YamlRejected as e:
            self.problems.append(e.problem)
            return None
        if doc is None:
            self.problems.append(Problem(SourceMark(shown, 1, 1), "empty tree file",
                                         "a tree file starts with 'tree: <name>' and has a 'root:'"))
            return None
        try:
            return self._read_tree(doc, shown)
        except RecursionError:
            self.problems.append(Problem(SourceMark(shown), "tree nesting is too deep"))
            return None

    def _read_tree(self, doc: yaml.Node, shown: str) -> TreeSpec | None:
        header = read_header(doc, shown, self.problems)
        if header is None:
            return None
        reader = NodeReader(shown, self.problems, self.include)
        root = reader.root(header.root_node, header.root_mark)
        if root is None:
            return None
        return TreeSpec(header.name, shown, header.description, header.params, header.inputs,
                        header.outputs, root, mark_of(shown, doc.start_mark))

    # ------------------------------------------------------------------ includes
    def include(self, rel: str, mark: SourceMark) -> TreeSpec | None:
        """Resolve and load included file ``rel`` named at ``mark``; None after recording why not."""
        problem = self._check_include_path(rel[len(PACKAGED_PREFIX):] if is_packaged(rel) else rel)
        if problem:
            self.problems.append(Problem(mark, problem, "include paths are relative to the tree search path"))
            return None
        found = self._find(rel, mark)
        if found is None:
            return None
        real, shown = found
        chain = [s for _, s, _ in self._stack]
        if any(r == real for r, _, _ in self._stack):
            start = next(i for i, (r, _, _) in enumerate(self._stack) if r == real)
            cycle = " -> ".join(chain[start:] + [shown])
            self.problems.append(Problem(mark, f"include cycle: {cycle}", "a tree may not include itself"))
            return None
        return self.load_file(real, shown)

    @staticmethod
    def _check_include_path(rel: str) -> str:
        if not rel:
            return "include path is empty"
        if rel.startswith(("/", "\\", "~")) or PureWindowsPath(rel).is_absolute() or PureWindowsPath(rel).drive:
            return f"include path '{rel}' is absolute"
        if ".." in PurePosixPath(rel.replace("\\", "/")).parts:
            return f"include path '{rel}' leaves the tree search path ('..')"
        return ""

    def _find(self, rel: str, mark: SourceMark) -> tuple[Path, str] | None:
        if is_packaged(rel):
            return self._find_in([(packaged_dir(), PACKAGED_PREFIX)], rel[len(PACKAGED_PREFIX):], mark,
                                 "packaged trees: " + ", ".join(p.name for p in sorted(packaged_dir().glob("*.yaml"))))
        # The including file's directory, as it was found (shown as in its own marks).
        _, shown, found_in = self._stack[-1] if self._stack else (None, self.shown_top, self.top.parent)
        own = (found_in, _shown_dir(shown))
        dirs = [own] + [(d, str(d)) for d in self.dirs if d.resolve() != found_in.resolve()]
        return self._find_in(dirs, rel, mark, "searched: " + ", ".join(shown for _, shown in dirs))

    def _find_in(self, dirs: list[tuple[Path, str]], rel: str, mark: SourceMark,
                 hint: str) -> tuple[Path, str] | None:
        """Return (real path, shown name) of ``rel`` in the first of ``dirs`` (directory, shown prefix) holding it."""
        for d, shown_dir in dirs:
            candidate = d / rel
            if not candidate.is_file():
                continue
            real, root = candidate.resolve(), d.resolve()
            if not real.is_relative_to(root):
                self.problems.append(Problem(mark, f"include '{rel}' resolves outside the tree search path "
                                                   f"(a symlink to {os.path.basename(real)})",
                                             "included trees must live inside a search directory"))
                return None
            return real, _join(shown_dir, rel)
        self.problems.append(Problem(mark, f"included tree '{rel}' not found", hint))
        return None


def _shown_dir(shown: str) -> str:
    """Return the directory part of a file as shown in marks ('frida:' for a packaged tree)."""
    if is_packaged(shown):
        parent = str(PurePosixPath(shown[len(PACKAGED_PREFIX):]).parent)
        return PACKAGED_PREFIX + ("" if parent == "." else parent)
    parent = str(Path(shown).parent)
    return "." if parent == "" else parent


def _join(shown_dir: str, rel: str) -> str:
    if shown_dir == PACKAGED_PREFIX:
        return PACKAGED_PREFIX + rel
    if shown_dir.startswith(PACKAGED_PREFIX):
        return f"{shown_dir}/{rel}"
    return rel if shown_dir == "." else str(Path(shown_dir) / rel)


def load_spec_problems(path: Path | str,
                       search_path: Sequence[Path | str] = ()) -> tuple[TreeSpec | None, list[Problem]]:
    """Load a tree file; return the spec (None when unreadable) and every problem."""
    loader = Loader(path, search_path)
    spec = loader.load()
    return spec, loader.problems


def rename(spec: TreeSpec, name: str) -> TreeSpec:
    """Return ``spec`` with its root renamed (how an include names the subtree it inlines)."""
    return dataclasses.replace(spec, root=dataclasses.replace(spec.root, name=name))
