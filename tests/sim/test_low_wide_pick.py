"""A low slab wider than the opening from every side is picked by the low config, after the top config
found nothing: a real pick in the sim, judged by the oracle."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt.backends.sim.robot import pybullet_data_path
from frida_bt.backends.sim.scenes import load_spec
from frida_bt.bench.objects import prepare
from frida_bt.bench.tree import one_run

pytestmark = [pytest.mark.sim, pytest.mark.slow]

TREE = str(Path(__file__).resolve().parents[2] / "trees" / "pick.yaml")
LOW = "pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/first_look/undisturbed/grasp_configs/frontal_first/low_grasps"


def test_a_stepped_slab_93_to_111_mm_across_is_lifted_by_the_low_config(tmp_path: Path) -> None:
    # random_urdfs/344: 33 mm high, 93-111 mm across seen from above at any yaw; the top config finds no
    # grasp of it (its walls are too short for min_patch), the low config takes a raised part of it.
    urdf = Path(pybullet_data_path()) / "random_urdfs" / "344" / "344.urdf"
    scenes, widths, unusable = prepare([urdf], load_spec("empty"), tmp_path)
    assert not unusable and widths["obj_344"] < 0.078  # it can be held, only not across its top
    run = one_run(TREE, {"object": "obj_344"}, "sim", 3000, None, 600.0, str(scenes["obj_344"]))
    assert run["status"] == "SUCCESS", run["failure"]
    assert run["oracle"]["lifted"] and run["oracle"]["held"] and run["oracle"]["clean"]
    assert LOW in run["branches"]  # the top config failed first: the low one is the fallback that held
    assert f"{LOW}/low_top_grasps/grasps" not in run["branches"]  # its first grasp held
