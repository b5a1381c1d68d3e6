"""The object library: every part really exists in pybullet, containers hold things, labels and masses."""

from __future__ import annotations

import pytest

from frida_bt.backends.sim.objects import DISTRACTORS, LIBRARY
from frida_bt.backends.sim.world import SimConfig, SimWorld

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def world():
    spec = {"name": "all", "clutter": "low", "area": {"x": [-0.5, 0.5], "y": [-0.9, -0.2]},
            "objects": [{"kind": k} for k in LIBRARY]}
    w = SimWorld(SimConfig(scene=spec, seed=0, camera_width=32, camera_height=24))
    yield w
    w.close()


def test_every_part_is_a_collision_and_a_visual_shape(world) -> None:
    for name, obj in world.objects.items():
        collision = world.p.getCollisionShapeData(obj.body_id, -1, physicsClientId=world.client)
        visual = world.p.getVisualShapeData(obj.body_id, physicsClientId=world.client)
        assert len(collision) == len(visual) == len(obj.spec.parts), name


def test_objects_rest_upright_on_the_table_with_their_real_mass(world) -> None:
    world.step(0.5)
    for name, obj in world.objects.items():
        assert obj.bottom_z() == pytest.approx(world.table.top_z, abs=0.003), name
        mass = world.p.getDynamicsInfo(obj.body_id, -1, physicsClientId=world.client)[0]
        assert mass == pytest.approx(obj.spec.mass) and 0.02 <= mass <= 0.5
    assert world.oracle()["knocked_over"] == []


def test_library_covers_the_seed_objects_with_labels() -> None:
    assert {"bottle", "can", "cup", "mug", "plate", "bowl", "fork", "knife", "spoon"} <= set(LIBRARY)
    assert set(DISTRACTORS) <= set(LIBRARY)
    assert all(spec.label and spec.friction >= 0.5 for spec in LIBRARY.values())
    assert {k for k, s in LIBRARY.items() if s.container} == {"cup", "mug", "bowl"}
