"""A body that does not rest on the face its file stands it on is at rest by t = 0, so the first look sees it
where the arm will find it (world._settle)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from frida_bt.backends.sim.world import SimConfig, SimWorld
from tests.sim.conftest import pick_alone, random_urdf_scene

pytestmark = pytest.mark.sim



def tipping_blob_scene(tmp_path: Path, placement: str = "") -> Path:
    # random_urdfs/121 set down upright in its URDF frame tips over onto another face: 20 mm and 14 deg
    # between 0.3 s and 0.7 s after it is placed
    return random_urdf_scene(tmp_path, "121", "blob", placement)


def _angle(q1: tuple[float, ...], q2: tuple[float, ...]) -> float:
    dot = abs(sum(a * b for a, b in zip(q1, q2)))
    return 2.0 * math.acos(min(1.0, dot))


def test_a_tipping_body_is_at_rest_by_t0_and_stays_where_it_was_seen(tmp_path: Path) -> None:
    scene = tipping_blob_scene(tmp_path, ", x: -0.03, y: -0.47, yaw: 2.3")
    with SimWorld(SimConfig(scene=scene, seed=0)) as world:
        blob = world.objects["blob"]
        start = blob.pose()
        assert world.rest_orientation["blob"] == start.orientation
        world.run_for(1.0)
        end = blob.pose()
    assert math.dist(start.position, end.position) < 0.001
    assert _angle(start.orientation, end.orientation) < math.radians(1.0)


@pytest.mark.slow
def test_a_blob_that_tips_when_set_down_is_picked_cleanly(tmp_path: Path) -> None:
    # alone on the table as the object-set bench lays it out (seed 3000); before the world settled until at
    # rest, the first look saw it tipping and all grasps closed beside it (NO_GRASP after 5 GRASP_FAILED)
    pick_alone(tmp_path, "121", "blob")
