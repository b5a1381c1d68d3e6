"""Fixtures shared by every test area.

* ``FRIDA_BT_RAISE_BUGS=1``: a bug in our own code raises out of ``run()`` (and out of a
  ``frida-bt`` subprocess, which inherits it) instead of ending the run as INTERNAL_ERROR, so
  no test passes on a bug that a recovery branch or a failure check would hide.
* ``_clean_blackboard`` (autouse): py_trees keeps one process-global
  blackboard; clearing it around each test keeps tests independent.
* ``repo_root``, ``trees_dir``: where the project's files are.
* ``tree_file``: write a tree's YAML text to a temporary file and return its path.
"""

from __future__ import annotations

import os
import textwrap
from collections.abc import Callable, Iterator
from pathlib import Path

import py_trees
import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent

os.environ["FRIDA_BT_RAISE_BUGS"] = "1"


@pytest.fixture(autouse=True)
def _clean_blackboard() -> Iterator[None]:
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


@pytest.fixture
def repo_root() -> Path:
    """The checkout's root directory."""
    return REPO_ROOT


@pytest.fixture
def trees_dir() -> Path:
    """The project's ``trees/`` directory."""
    return REPO_ROOT / "trees"


@pytest.fixture
def tree_file(tmp_path: Path) -> Callable[..., Path]:
    """Return ``make(text, name='t.yaml')`` writing dedented YAML under tmp_path."""

    def make(text: str, name: str = "t.yaml") -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip())
        return path

    return make
