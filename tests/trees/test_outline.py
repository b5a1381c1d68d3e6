"""Drawings that fold (depth, includes), show params and keys, and list the data flow; the docs' pictures."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from frida_bt.errors import UsageError
from frida_bt.trees import load_tree, render
from frida_bt.trees.outline import View

REPO = Path(__file__).resolve().parents[2]


def _tree(write) -> Path:
    write("tree: sub\nroot:\n  sequence:\n    name: sub\n    children: [t_probe: {label: x}, t_refine]\n"
          .replace("[t_probe: {label: x}, t_refine]", "[{t_probe: {label: x}}, t_refine]"), "sub.yaml")
    return write("tree: top\nroot:\n  sequence:\n    name: top\n    children:\n"
                 "      - include: {name: inner, tree: sub.yaml}\n"
                 "      - retry: {attempts: 2, child: {t_probe: {label: y, attempts: 3}}}\n")


def test_collapse_includes_draws_each_include_as_one_box(write) -> None:
    drawn = render(_tree(write), "unicode", view=View(collapse_includes=True))
    assert drawn.splitlines() == ["{-} top", "    [+] inner  [sub.yaml]", "    -^- retry", "        --> t_probe"]


def test_depth_folds_what_lies_below(write) -> None:
    drawn = render(_tree(write), "unicode", view=View(depth=1))
    assert drawn.splitlines() == ["{-} top", "    [+] inner  (+2 nodes)", "    [+] retry  (+1 nodes)"]


def test_details_show_every_param_and_the_keys(write) -> None:
    drawn = render(_tree(write), "unicode", view=View(details=True)).splitlines()
    assert drawn[2] == "        --> t_probe  {label: x}  writes t_target"
    assert drawn[3] == "        --> t_refine  reads t_target  writes t_target"
    assert drawn[5] == "        --> t_probe  {label: y, attempts: 3}  writes t_target"  # a changed param shows


def test_dataflow_lists_who_writes_and_who_reads_each_key(write) -> None:
    assert render(_tree(write), "dataflow").splitlines() == [
        "t_target",
        "    written by top/inner/t_probe",
        "    written by top/inner/t_refine",
        "    written by top/retry/t_probe",
        "    read by    top/inner/t_refine",
    ]


def test_folding_a_built_tree_is_refused(write) -> None:
    with pytest.raises(UsageError, match="need a tree file"):
        render(load_tree(_tree(write)), "unicode", view=View(depth=1))


def test_mermaid_and_dot_draw_a_folded_include_with_its_file(write) -> None:
    view = View(collapse_includes=True)
    assert 'top_inner["inner<br/>[sub.yaml]"]' in render(_tree(write), "mermaid", view=view)
    assert "inner\\n[sub.yaml]" in render(_tree(write), "dot", view=view)


@pytest.mark.parametrize("tree", sorted(p.stem for p in (REPO / "trees").glob("*.yaml")))
def test_every_packaged_tree_has_a_readable_picture_in_the_docs(tree: str) -> None:
    png = REPO / "docs" / "images" / "trees" / f"{tree}.png"
    assert png.exists() and (png.with_suffix(".svg")).exists(), "run tools/tree_images.py"
    width, height = struct.unpack(">II", png.read_bytes()[16:24])
    assert width <= 2000 and height <= 2000
    assert f"docs/images/trees/{tree}.png" in (REPO / "README.md").read_text()
