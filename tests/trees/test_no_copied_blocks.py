"""No copied blocks in the packaged trees: a repeated block is an include, written once.

The ``duplicates`` tool reads code, not YAML, so the trees have this check of their own.
The rule, over the ``root`` of every file in trees/ (and across files):

* a *node* is a leaf, a composite, a decorator or an include, as the tree file writes it;
  its *form* is what the file writes with every ``name`` and ``doc`` left out (they do not
  change what the block does);
* a block of at least ``MIN_NODES`` nodes with at least ``MIN_WEIGHT`` nodes and values
  together (a retry of one move_joints with its three values weighs five) must not have
  the same form at two places;
* nor may a block of at least ``MIN_SHAPE_NODES`` nodes have the same *shape* (the form
  with every value replaced) at two places: near-identical blocks that differ only in
  values are one parameterised include.

A place is reported once, at its largest repeated block, as ``file:line``.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import yaml

from frida_bt.behaviours import BEHAVIOURS
from frida_bt.trees.nodetypes import NODE_TYPES

TREES = Path(__file__).resolve().parents[2] / "trees"
MIN_NODES, MIN_WEIGHT, MIN_SHAPE_NODES = 2, 5, 4
LEFT_OUT = frozenset({"name", "doc"})


@dataclass(frozen=True)
class Block:
    """One node of a tree file: where it is, its form and shape (JSON text), its node and value counts."""

    where: str
    form: str
    shape: str
    nodes: int
    values: int


def _kinds() -> frozenset[str]:
    return frozenset(NODE_TYPES.names()) | frozenset(BEHAVIOURS.names()) | {"include"}


def _is_node(n: yaml.Node, kinds: frozenset[str]) -> bool:
    if isinstance(n, yaml.ScalarNode):
        return n.value in kinds
    return isinstance(n, yaml.MappingNode) and len(n.value) == 1 and n.value[0][0].value in kinds


def _plain(n: yaml.Node, shape: bool) -> Any:
    """The node's form (``shape``: with every value replaced by '_'), names and docs left out."""
    if isinstance(n, yaml.MappingNode):
        return {k.value: _plain(v, shape) for k, v in n.value if k.value not in LEFT_OUT}
    if isinstance(n, yaml.SequenceNode):
        return [_plain(v, shape) for v in n.value]
    return "_" if shape and not _is_node(n, KINDS) else n.value


KINDS = _kinds()


def _blocks(n: yaml.Node, file: str, out: list[Block]) -> tuple[int, int]:
    """Collect every node under ``n`` into ``out``; return (nodes, values) below and at ``n``."""
    nodes = values = 0
    if isinstance(n, yaml.MappingNode):
        for k, v in n.value:
            if k.value in LEFT_OUT:
                continue
            below = _blocks(v, file, out)
            nodes, values = nodes + below[0], values + below[1]
    elif isinstance(n, yaml.SequenceNode):
        for v in n.value:
            below = _blocks(v, file, out)
            nodes, values = nodes + below[0], values + below[1]
    elif not _is_node(n, KINDS):
        values = 1
    if _is_node(n, KINDS):
        nodes += 1
        out.append(Block(f"{file}:{n.start_mark.line + 1}", json.dumps(_plain(n, False), sort_keys=True),
                         json.dumps(_plain(n, True), sort_keys=True), nodes, values))
    return nodes, values


def blocks_of(paths: list[Path]) -> list[Block]:
    """Every node of the ``root`` of each file."""
    out: list[Block] = []
    for path in paths:
        doc = yaml.compose(path.read_text(encoding="utf-8"))
        root = next((v for k, v in doc.value if k.value == "root"), None) if isinstance(doc, yaml.MappingNode) else None
        if root is not None:
            _blocks(root, path.name, out)
    return out


def copies(blocks: list[Block]) -> list[str]:
    """One line per repeated block under the rule above, the largest repeated block of a place only."""
    groups: dict[tuple[str, str], list[Block]] = defaultdict(list)
    for b in blocks:
        if b.nodes >= MIN_NODES and b.nodes + b.values >= MIN_WEIGHT:
            groups[("same", b.form)].append(b)
        if b.nodes >= MIN_SHAPE_NODES:
            groups[("shape", b.shape)].append(b)
    repeated = sorted((g for g in groups.items() if len(g[1]) > 1), key=lambda g: -g[1][0].nodes)
    found, reported = [], set()
    for (how, _), places in repeated:
        fresh = [p.where for p in places if p.where not in reported]
        if len(fresh) < 2:
            continue
        reported.update(p.where for p in places)
        found.append(f"{how} block of {places[0].nodes} nodes at {', '.join(p.where for p in places)}")
    return found


def _write(tmp_path: Path, name: str, root: str) -> Path:
    path = tmp_path / name
    path.write_text(f"tree: {path.stem}\nroot:\n{root}", encoding="utf-8")
    return path


def test_no_packaged_tree_holds_a_copied_block() -> None:
    files = sorted(TREES.glob("*.yaml"))
    assert len(files) >= 10
    assert copies(blocks_of(files)) == []


RETRY = """\
        retry:
          attempts: 5
          child:
            move_joints: {name: NAME, pose: nav_pose, velocity: 0.5}
"""


def test_a_retry_copied_into_two_files_is_found_whatever_its_names(tmp_path: Path) -> None:
    a = _write(tmp_path, "a.yaml", "  sequence:\n    children:\n      - clear_scene\n      - \n" + RETRY.replace("NAME", "x"))
    b = _write(tmp_path, "b.yaml", "  selector:\n    children:\n      -\n" + RETRY.replace("NAME", "y"))
    assert copies(blocks_of([a, b])) == ["same block of 2 nodes at a.yaml:7, b.yaml:6"]


def test_blocks_alike_but_for_their_values_are_found(tmp_path: Path) -> None:
    block = """\
  sequence:
    children:
      - is_one_of: {value: V, options: [top]}
      - generate_grasps: {config: V}
      - try_each: {candidates: grasps, item: grasp, child: open_gripper}
"""
    a = _write(tmp_path, "a.yaml", block.replace("V", "top"))
    b = _write(tmp_path, "b.yaml", block.replace("V", "frontal"))
    assert copies(blocks_of([a, b])) == ["shape block of 5 nodes at a.yaml:3, b.yaml:3"]


@pytest.mark.parametrize("root", [
    "  retry: {attempts: 5, child: {move_joints: {pose: nav_pose, velocity: 0.5}}}\n",   # once only
    "  sequence: {children: [open_gripper, open_gripper, open_gripper]}\n",             # leaves, no block
])
def test_a_block_written_once_or_a_repeated_leaf_is_no_copy(tmp_path: Path, root: str) -> None:
    assert copies(blocks_of([_write(tmp_path, "a.yaml", root)])) == []
