"""A bar 30 mm high lying on the table is picked from above (the top config's low grip)."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt.backends.sim.robot import pybullet_data_path

pytestmark = pytest.mark.sim

TREES = Path(__file__).resolve().parents[2] / "trees"


@pytest.mark.slow
def test_a_low_bar_is_picked_from_above(tmp_path: Path) -> None:
    from frida_bt.runtime import run

    # random_urdfs/033 alone on the table, as the object-set bench lays it out (seed 3000): 30 mm high,
    # 30 mm wide, 94 mm long.  Every top hand died on the tips' sweep, the table clearance after
    # re-centring, or a side patch shorter than min_patch: NO_GRASP (valid 0 of 309 placed).
    urdf = Path(pybullet_data_path()) / "random_urdfs" / "033" / "033.urdf"
    scene = tmp_path / "bar.yaml"
    scene.write_text(f"name: bar\nobjects:\n  - {{kind: urdf, path: {urdf}, label: bar}}\ntarget: bar\n")
    result = run(TREES / "pick.yaml", {"object": "bar"}, backends="sim", scene=str(scene), seed=3000)
    assert result.status == "SUCCESS", result.failure
    oracle = result.oracle
    assert oracle is not None and oracle["lifted"] and oracle["held"]
    assert oracle["clean"] and oracle["knocked_over"] == [] and oracle["arm_collisions"] == []
