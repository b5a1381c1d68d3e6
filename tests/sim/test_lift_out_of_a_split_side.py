"""A blob whose far, lower side the view splits off as a neighbour is lifted: that neighbour's padded box
overlaps the held blob's at the grasp, and a straight lift cannot deepen the overlap (motion/planner.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt.backends.sim.robot import pybullet_data_path

pytestmark = pytest.mark.sim

TREES = Path(__file__).resolve().parents[2] / "trees"


@pytest.mark.slow
def test_a_blob_with_its_far_side_split_off_is_picked_cleanly(tmp_path: Path) -> None:
    from frida_bt.runtime import run

    # random_urdfs/283 alone on the table, as the object-set bench lays it out (seed 3000): its far side,
    # 43-51 mm up and 30 mm off the rest, is other_0; every lift failed CARTESIAN_INCOMPLETE before
    urdf = Path(pybullet_data_path()) / "random_urdfs" / "283" / "283.urdf"
    scene = tmp_path / "blob.yaml"
    scene.write_text(f"name: blob\nobjects:\n  - {{kind: urdf, path: {urdf}, label: blob}}\ntarget: blob\n")
    result = run(TREES / "pick.yaml", {"object": "blob"}, backends="sim", scene=str(scene), seed=3000)
    assert result.status == "SUCCESS", result.failure
    oracle = result.oracle
    assert oracle is not None and oracle["lifted"] and oracle["held"]
    assert oracle["clean"] and oracle["knocked_over"] == [] and oracle["arm_collisions"] == []
