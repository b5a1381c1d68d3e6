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


def test_a_slab_lying_flat_wider_than_the_opening_is_lifted_by_the_low_config(tmp_path: Path) -> None:
    # random_urdfs/470: a slab 25-30 mm thick, set down on its edge, falls flat at load (about 90 x 150 mm
    # seen from above); the top config's grasp of it does not hold, the low config's first grasp does.
    urdf = Path(pybullet_data_path()) / "random_urdfs" / "470" / "470.urdf"
    scenes, widths, unusable = prepare([urdf], load_spec("empty"), tmp_path)
    assert not unusable and widths["obj_470"] < 0.078  # it can be held, only not across its top
    run = one_run(TREE, {"object": "obj_470"}, "sim", 3000, None, 600.0, str(scenes["obj_470"]))
    assert run["status"] == "SUCCESS", run["failure"]
    assert run["oracle"]["lifted"] and run["oracle"]["held"] and run["oracle"]["clean"]
    assert LOW in run["branches"]  # the top config failed first: the low one is the fallback that held
    assert f"{LOW}/low_top_grasps/grasps" not in run["branches"]  # its first grasp held
