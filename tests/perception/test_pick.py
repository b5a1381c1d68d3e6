"""Pick perception on ray-cast clouds against ground truth: cluster IoU, plane height, primitives."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from frida_bt.backends.perception import pick
from frida_bt.backends.perception import synthetic as syn
from frida_bt.backends.perception.config import PickConfig
from frida_bt.errors import BackendError
from frida_bt.types import Code

pytestmark = pytest.mark.sim


def _scene_points(seed, small, render_cloud, gap=0.02):
    rng = np.random.default_rng(seed)
    scene, target = syn.tabletop_scene(rng, distractors=3, gap=gap)
    t = scene.shapes[0]
    camera = syn.look_at(syn.TABLE_STARE_EYE, (t.x, t.y, 0.0))
    points, labels = render_cloud(scene, camera, small, rng, noise=0.001)
    obj = points[labels == target]
    point = obj[np.argmin(np.linalg.norm(obj - np.median(obj, axis=0), axis=1))]
    return scene, points, labels, tuple(point)


def _iou(idx: np.ndarray, truth: np.ndarray) -> float:
    pred = np.zeros(len(truth), dtype=bool)
    pred[idx] = True
    return float((pred & truth).sum() / (pred | truth).sum())


def test_target_recovered_with_a_distractor_2cm_away_in_every_scene(small, render_cloud) -> None:
    ious = []
    for seed in range(25):
        scene, points, labels, point = _scene_points(seed, small, render_cloud)
        near = scene.shapes[1]
        gap = math.hypot(near.x - scene.shapes[0].x, near.y - scene.shapes[0].y) - syn.footprint_radius(
            near) - syn.footprint_radius(scene.shapes[0])
        assert gap == pytest.approx(0.02, abs=1e-9)  # the scene really has its 2 cm neighbour
        seg = pick.segment(points, point, PickConfig(), seed=seed)
        ious.append(_iou(seg.object_idx, labels == 1))
    assert min(ious) >= 0.8, ious
    assert float(np.median(ious)) >= 0.93


def test_plane_is_the_table_within_a_millimetre(small, render_cloud) -> None:
    for seed in range(5):
        _, points, _, point = _scene_points(seed, small, render_cloud)
        a, b, c, d = pick.segment(points, point, PickConfig(), seed=seed).plane
        assert c > math.cos(math.radians(1.0))
        assert abs(-d / c) < 0.001  # the table top is z = 0


def test_others_and_table_are_separated_from_the_object(small, render_cloud) -> None:
    _, points, labels, point = _scene_points(3, small, render_cloud)
    seg = pick.segment(points, point, PickConfig(), seed=0)
    assert np.mean(labels[seg.table_idx] == syn.TABLE) > 0.99
    assert np.all(labels[seg.others_idx] != 1)
    assert len(np.unique(seg.other_labels)) >= 1
    assert set(np.unique(labels[seg.others_idx])) <= {2, 3, 4}


def test_same_seed_same_cluster(small, render_cloud) -> None:
    _, points, _, point = _scene_points(7, small, render_cloud)
    a = pick.segment(points, point, PickConfig(), seed=11)
    b = pick.segment(points, point, PickConfig(), seed=11)
    assert np.array_equal(a.object_idx, b.object_idx) and a.plane == b.plane


def test_point_far_from_everything_fails_no_cluster(small, render_cloud) -> None:
    _, points, _, _ = _scene_points(1, small, render_cloud)
    with pytest.raises(BackendError) as e:
        pick.segment(points, (0.5, -1.2, 0.01), PickConfig(), seed=0)  # bare table corner
    assert e.value.failure.code == Code.NO_CLUSTER


def test_no_horizontal_plane_fails_no_plane(render_cloud) -> None:
    rng = np.random.default_rng(0)
    wall = rng.uniform(-0.3, 0.3, (5000, 3))
    wall[:, 1] = -0.6 + 0.001 * rng.normal(size=5000)  # a vertical wall, nothing horizontal
    with pytest.raises(BackendError) as e:
        pick.segment(wall, (0.0, -0.6, 0.0), PickConfig(), seed=0)
    assert e.value.failure.code == Code.NO_PLANE


def test_primitives_name_table_object_and_others(small, render_cloud) -> None:
    scene, points, _, point = _scene_points(2, small, render_cloud)
    cluster = pick.pick_cluster(points, "bottle", point, PickConfig(), seed=0)
    ids = [p.id for p in cluster.primitives]
    assert ids[0] == "table" and ids[1] == "bottle"
    assert ids[2:] == [f"other_{i}" for i in range(len(ids) - 2)] and len(ids) >= 3
    table = cluster.primitives[0]
    assert table.shape == "box" and table.dimensions[2] == pytest.approx(0.025)
    assert table.pose.position[2] + table.dimensions[2] / 2 == pytest.approx(0.0, abs=0.001)  # top on the plane
    assert cluster.scene_points is not None and len(cluster.scene_points) > len(cluster.points) / 50


def test_fitted_cylinder_matches_the_true_cylinder(small, render_cloud) -> None:
    truth = syn.Cylinder(1, 0.05, -0.6, 0.035, 0.15)
    scene = syn.Scene((truth,))
    camera = syn.look_at(syn.TABLE_STARE_EYE, (truth.x, truth.y, 0.0))
    rng = np.random.default_rng(0)
    points, _ = render_cloud(scene, camera, small, rng, noise=0.001)
    cluster = pick.pick_cluster(points, "can", (truth.x, truth.y - truth.radius, 0.1), PickConfig(), seed=0)
    obj = cluster.primitives[1]
    assert obj.shape == "cylinder"
    assert obj.dimensions[0] == pytest.approx(truth.radius + 0.005, abs=0.004)
    assert obj.dimensions[1] == pytest.approx(truth.height + 0.005, abs=0.004)
    assert math.dist(obj.pose.position[:2], (truth.x, truth.y)) < 0.004


def test_spheres_mode_is_fridas_voxel_spheres(small, render_cloud) -> None:
    _, points, _, point = _scene_points(4, small, render_cloud)
    config = dataclasses.replace(PickConfig(), primitive="spheres")
    cluster = pick.pick_cluster(points, "can", point, config, seed=0)
    spheres = [p for p in cluster.primitives if p.id.startswith("can_")]
    assert spheres and all(p.shape == "sphere" and p.dimensions == (0.015,) for p in spheres)


def _mug_with_split_handle(render_cloud, small, part: syn.Box) -> tuple[np.ndarray, np.ndarray, tuple]:
    body = syn.Cylinder(1, 0.0, -0.5, 0.04, 0.095)
    scene = syn.Scene(shapes=(body, part))
    camera = syn.look_at(syn.TABLE_STARE_EYE, (0.0, -0.5, 0.0))
    points, labels = render_cloud(scene, camera, small, np.random.default_rng(0))
    obj = points[labels == 1]
    return points, labels, tuple(obj[np.argmin(np.linalg.norm(obj - np.median(obj, axis=0), axis=1))])


@pytest.mark.parametrize(("part", "joined"), [
    (syn.Box(2, 0.0, -0.5 + 0.04 + 0.018 + 0.006, (0.03, 0.012, 0.012), z0=0.07), True),  # a handle seen alone
    (syn.Box(2, 0.0, -0.5 + 0.04 + 0.018 + 0.015, (0.03, 0.03, 0.06), z0=0.07), False),  # rises above the mug
    (syn.Box(2, 0.0, -0.5 + 0.04 + 0.02 + 0.015, (0.03, 0.03, 0.03)), False),  # stands on the table 2 cm away
    (syn.Box(2, 0.0, -0.5 + 0.04 + 0.014 + 0.006, (0.03, 0.012, 0.008), z0=0.012), True),  # a low strip 14 mm off
])
def test_a_part_split_off_the_object_joins_it_and_neighbours_stay_apart(small, render_cloud, part, joined) -> None:
    points, labels, point = _mug_with_split_handle(render_cloud, small, part)
    seg = pick.segment(points, point, PickConfig(), seed=0)
    assert (labels == 2).sum() > 20  # the part is in view
    in_object = np.isin(np.flatnonzero(labels == 2), seg.object_idx).mean()
    assert in_object == (1.0 if joined else 0.0)
    kept = pick.segment(points, point, PickConfig(fragment_gap=0.0), seed=0)
    assert not np.isin(np.flatnonzero(labels == 2), kept.object_idx).any()  # DBSCAN alone splits it
