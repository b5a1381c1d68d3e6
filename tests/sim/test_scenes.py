"""Scene specs and the seeded generator: determinism, reach, errors with remedies."""

from __future__ import annotations

import math

import pytest

from frida_bt.backends.sim.scenes import DEFAULT_AREA, footprint_radius, generate, load_spec, scene_names
from frida_bt.backends.sim.world import SimConfig, SimWorld
from frida_bt.errors import UsageError


def test_same_seed_same_layout_and_different_seed_different_layout() -> None:
    a, b, c = generate("default", 7), generate("default", 7), generate("default", 8)
    assert a.objects == b.objects
    assert [o.position for o in a.objects] != [o.position for o in c.objects]


@pytest.mark.parametrize("name", scene_names())
@pytest.mark.parametrize("seed", range(5))
def test_every_packaged_scene_places_objects_apart_and_in_reach(name: str, seed: int) -> None:
    layout = generate(name, seed)
    for i, o in enumerate(layout.objects):
        x, y, _ = o.position
        assert math.hypot(x, y) < 0.72  # the xArm6 reaches 0.7 m; objects sit well inside
        if o.support == "table":
            assert DEFAULT_AREA["x"][0] - 1e-9 <= x <= DEFAULT_AREA["x"][1] + 1e-9 or "area" in layout.spec
        for other in layout.objects[i + 1:]:
            if other.support == o.support:
                gap = math.dist(o.position[:2], other.position[:2]) - footprint_radius(o.spec) - footprint_radius(
                    other.spec)
                assert gap >= 0.012 - 1e-9


@pytest.mark.sim
def test_the_same_seed_gives_the_same_world_after_settling() -> None:
    poses = []
    for _ in range(2):
        with SimWorld(SimConfig(scene="clutter", seed=3, camera_width=32, camera_height=24)) as w:
            w.step(0.5)
            poses.append({n: o.pose() for n, o in w.objects.items()})
    assert poses[0] == poses[1]


def test_unknown_scene_and_kind_are_usage_errors_that_list_the_known_ones(tmp_path) -> None:
    with pytest.raises(UsageError, match="unknown scene 'kitchen'.*default"):
        load_spec("kitchen")
    with pytest.raises(UsageError, match="(?s)unknown object kind 'vase'.*hint: known: bottle"):
        generate({"name": "x", "objects": [{"kind": "vase"}]}, 0)
    path = tmp_path / "mine.yaml"
    path.write_text("name: mine\nobjects:\n  - {kind: can, x: 0.1, y: -0.4}\n")
    layout = generate(str(path), 0)
    assert [(o.name, o.position[:2]) for o in layout.objects] == [("can", (0.1, -0.4))]


def test_an_impossible_layout_says_how_to_fix_it() -> None:
    spec = {"name": "crowded", "objects": [{"kind": "plate", "x": 0.0, "y": -0.45}, {"kind": "plate", "x": 0.0,
                                                                                      "y": -0.45}]}
    with pytest.raises(UsageError, match="(?s)could not place .plate_2.*widening"):
        generate(spec, 0)


@pytest.mark.sim
def test_reset_rebuilds_another_scene_in_the_same_client() -> None:
    with SimWorld(SimConfig(scene="default", seed=0, camera_width=32, camera_height=24)) as w:
        client = w.client
        w.step(0.5)
        w.reset("pour", seed=2)
        assert w.client == client and w.now == 0.0
        assert set(w.objects) == {"cup", "bowl"} and w.pour_counts()["in_source"] == 20
        fresh = generate("pour", 2)
        assert [o.position[:2] for o in fresh.objects] == [
            pytest.approx(w.objects[o.name].pose().position[:2], abs=1e-3) for o in fresh.objects]


def test_gui_without_a_display_is_a_usage_error(monkeypatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(UsageError, match="needs a display"):
        SimWorld(SimConfig(scene="empty", gui=True))
