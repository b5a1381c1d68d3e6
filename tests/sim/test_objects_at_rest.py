"""A scene starts at rest: an object that cannot stand as placed falls before t = 0, not during the pick.

Some of pybullet_data's random slabs (30 mm thick, 90 mm tall, standing on an edge) tip over by
themselves: after the fixed SETTLE_TIME they were still falling, the camera saw them standing, and the
fingers shut on nothing where the slab had been.  The world now settles until every object has been at
rest for REST_TIME; a pick whose fingers shut on nothing looks again (grasp_attempt.yaml), so an object
that fell during the pick stops the walk over its stale candidates.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from frida_bt.backends.sim import meshes
from frida_bt.backends.sim import world as sim_world
from frida_bt.backends.sim.world import SimConfig, SimWorld
from tests.sim.conftest import random_urdf_scene

pytestmark = pytest.mark.sim

TREES = Path(__file__).resolve().parents[2] / "trees"
SEED = 3000  # the object-set bench's first seed: the slab at a yaw it cannot stand at


def slab_scene(tmp_path: Path, number: str) -> Path:
    """A scene of random_urdfs/<number> alone, labelled obj_<number> (as the object-set bench writes it)."""
    return random_urdf_scene(tmp_path, number, f"obj_{number}")


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv(meshes.CACHE_ENV, str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def fixed_settle(monkeypatch: pytest.MonkeyPatch) -> None:
    """The settling before it waited for rest: SETTLE_TIME and no more."""
    monkeypatch.setattr(sim_world, "SETTLE_MAX_TIME", sim_world.SETTLE_TIME)


def _tilt_deg(world: SimWorld, name: str, spawned: tuple[float, float, float, float]) -> float:
    # the angle between the object's z axis now and as spawned (upright in its URDF frame)
    now = np.array(world.p.getMatrixFromQuaternion(world.objects[name].pose().orientation)).reshape(3, 3)
    then = np.array(world.p.getMatrixFromQuaternion(spawned)).reshape(3, 3)
    return math.degrees(math.acos(float(np.clip(now[:, 2] @ then[:, 2], -1.0, 1.0))))


def _spawn_orientation(world: SimWorld, name: str) -> tuple[float, float, float, float]:
    yaw = next(p.yaw for p in world.layout.objects if p.name == name)
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def test_a_slab_that_cannot_stand_has_fallen_and_is_at_rest_at_t0(tmp_path: Path, cache: Path) -> None:
    world = SimWorld(SimConfig(scene=str(slab_scene(tmp_path, "093")), seed=SEED))
    try:
        lin, ang = world.objects["obj_093"].velocity()
        assert lin < sim_world.AT_REST[0] and ang < sim_world.AT_REST[1]
        assert _tilt_deg(world, "obj_093", _spawn_orientation(world, "obj_093")) > 45.0  # lying, not standing
        assert world.now == 0.0
    finally:
        world.close()


def test_with_the_fixed_settle_the_slab_is_still_falling_at_t0(tmp_path: Path, cache: Path, fixed_settle) -> None:
    # the cause of the empty closes: the camera saw it mid-fall (45 deg, turning at over 1 rad/s), and it
    # lay on its face, its base 36 mm away, when the fingers came
    world = SimWorld(SimConfig(scene=str(slab_scene(tmp_path, "093")), seed=SEED))
    try:
        assert world.objects["obj_093"].velocity()[1] > 1.0
        assert 30.0 < _tilt_deg(world, "obj_093", _spawn_orientation(world, "obj_093")) < 60.0
    finally:
        world.close()


@pytest.mark.parametrize("scene", ["default", "clutter", "tableware"])
def test_a_scene_at_rest_after_the_settle_time_is_built_exactly_as_before(scene: str, monkeypatch) -> None:
    def poses(world: SimWorld) -> dict[str, tuple[float, ...]]:
        return {n: o.pose().position + o.pose().orientation for n, o in world.objects.items()}

    world = SimWorld(SimConfig(scene=scene, seed=1))
    now = poses(world)
    world.close()
    monkeypatch.setattr(sim_world, "SETTLE_MAX_TIME", sim_world.SETTLE_TIME)
    world = SimWorld(SimConfig(scene=scene, seed=1))
    try:
        assert poses(world) == now  # bit for bit: no step beyond SETTLE_TIME
    finally:
        world.close()


@pytest.mark.slow
def test_a_slab_that_fell_before_t0_is_picked_lying(tmp_path: Path, cache: Path) -> None:
    # obj_015 (30 x 91 x 125 mm) cannot stand on its edge at this yaw; lying on its face it is picked
    from frida_bt.runtime import run

    result = run(TREES / "pick.yaml", {"object": "obj_015"}, backends="sim",
                 scene=str(slab_scene(tmp_path, "015")), seed=SEED)
    assert result.status == "SUCCESS", result.failure
    assert result.oracle["lifted"] and result.oracle["held"] and result.oracle["knocked_over"] == []


@pytest.mark.slow
def test_a_slab_that_falls_during_the_pick_stops_the_walk_over_stale_candidates(tmp_path: Path, cache: Path,
                                                                                  fixed_settle) -> None:
    # With the fixed settle obj_333 falls while the arm moves to the first pre-grasp: the fingers shut on
    # nothing (no contact), the look from table_stare sees it 4 cm away, and the second look re-perceives
    # it instead of closing on the first look's other candidates (before: 16 empty closes in 90 s).
    from frida_bt.runtime import run

    result = run(TREES / "pick.yaml", {"object": "obj_333"}, backends="sim",
                 scene=str(slab_scene(tmp_path, "333")), seed=SEED)
    codes = [(r.failure.code, r.failure.node.rsplit("/", 1)[-1]) for r in result.failures]
    first = codes.index(("OBJECT_DISTURBED", "object_unmoved"))
    assert codes[first - 1] == ("GRASP_FAILED", "holding")  # after the first empty close
    assert sum(1 for c in codes[:first] if c == ("GRASP_FAILED", "holding")) == 1
    assert ("GUARD_FAILED", "undisturbed") in codes[first:]
    disturbed = next(r.failure for r in result.failures if r.failure.code == "OBJECT_DISTURBED")
    assert "first_look" in disturbed.node and "it moved or fell" in disturbed.message
