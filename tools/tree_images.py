"""Draw every packaged tree for the docs: docs/images/trees/<tree>.png and .svg.

    .venv/bin/python tools/tree_images.py        (or: make images)

Each tree is drawn with its includes folded into one box each (frida-bt render
--collapse-includes); a drawing wider than MAX_WIDTH pixels is drawn again one
level shallower (--depth) until it fits, so every picture stays readable.
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images" / "trees"
MAX_WIDTH = 2000
"""Pixels; wider PNGs are unreadable on a page."""


def png_size(data: bytes) -> tuple[int, int]:
    """Return (width, height) from a PNG's IHDR chunk."""
    return struct.unpack(">II", data[16:24])


def draw(tree: Path) -> tuple[int | None, tuple[int, int]]:
    """Write the tree's PNG and SVG; return the depth used (None: unlimited) and the PNG size."""
    from frida_bt.trees.outline import View
    from frida_bt.trees.render import render

    depth: int | None = None
    while True:
        view = View(depth=depth, collapse_includes=True)
        png = render(tree, "png", view=view)
        size = png_size(png)
        if size[0] <= MAX_WIDTH or depth == 1:
            break
        depth = _depth(tree) - 1 if depth is None else depth - 1
    (OUT / f"{tree.stem}.png").write_bytes(png)
    (OUT / f"{tree.stem}.svg").write_bytes(render(tree, "svg", view=view))
    return depth, size


def _depth(tree: Path) -> int:
    from frida_bt.trees.outline import View, prune
    from frida_bt.trees.render import load_for_render

    def levels(node) -> int:  # noqa: ANN001
        return 1 + max((levels(c) for c in node.children), default=0)

    return levels(prune(load_for_render(tree).decorated, View(collapse_includes=True)))


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    for tree in sorted((ROOT / "trees").glob("*.yaml")):
        depth, (w, h) = draw(tree)
        print(f"{tree.name}: {w} x {h} px" + (f" at --depth {depth}" if depth else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
