"""A small pick-like tree on the real loader and fakes, for the CLI's tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

MINI = """
tree: mini
description: a small pick-like tree for the CLI's tests
params:
  object: {type: str, required: true, doc: label to pick}
outputs: [pick_result]
root:
  sequence:
    name: mini
    children:
      - move_joints: {pose: table_stare}
      - retry:
          attempts: 3
          child:
            detect: {label: $object}
      - cluster_object
      - generate_grasps
      - try_each:
          candidates: grasps
          item: grasp
          max: 3
          child:
            sequence:
              children:
                - move_to_grasp
                - close_gripper
      - make_pick_result
      - lift
"""


@pytest.fixture
def mini_tree(tree_file: Callable[..., Path]) -> Path:
    """The mini tree's file."""
    return tree_file(MINI, "mini.yaml")
