"""Golden renders (unicode and mermaid) of every tree file in trees/."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

TREES = sorted((Path(__file__).resolve().parents[2] / "trees").glob("*.yaml"))


def test_there_are_trees_to_snapshot() -> None:
    assert TREES, "no tree files found in trees/"


@pytest.mark.parametrize("fmt", ["unicode", "mermaid"])
@pytest.mark.parametrize("tree", TREES, ids=[t.stem for t in TREES])
def test_render_matches_golden(tree: Path, fmt: str, tree_render_snapshot: Callable[..., str]) -> None:
    drawn = tree_render_snapshot(tree, fmt=fmt)
    assert drawn.strip()
