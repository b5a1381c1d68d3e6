"""Perception on pybullet SimWorld frames, judged by the sim's ground truth (segmentation, poses)."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import poll_settled
from frida_bt.backends.perception import heatmap, pick
from frida_bt.backends.perception.camera_perception import CameraPerception
from frida_bt.backends.perception.config import PickConfig
from frida_bt.bench.perception import SIM_SCENE, sim_recovery
from frida_bt.types import PlaceRequest

pytestmark = pytest.mark.sim

sim_world = pytest.importorskip("frida_bt.backends.sim.world")
scenes = pytest.importorskip("frida_bt.backends.sim.scenes")


def _world(scene, seed: int):
    return sim_world.SimWorld(sim_world.SimConfig(scene=scene, seed=seed))


def _unique_objects(world) -> list:
    counts = Counter(o.label for o in world.objects.values())
    return [o for o in world.objects.values() if counts[o.label] == 1]


@pytest.mark.parametrize("seed", [0, 1])
def test_sim_clusters_match_the_segmentation_and_the_table_height(seed: int) -> None:
    with _world(SIM_SCENE, seed) as world:
        frame = world.camera.capture()
        points = world.camera.point_cloud(frame)
        seg = frame.segmentation[np.isfinite(frame.depth) & (frame.segmentation != world.robot.body)]
        checked = 0
        for obj in _unique_objects(world):
            det = world.detector.detect(frame, obj.label)
            truth = seg == obj.body_id
            if det is None or truth.sum() < 200:
                continue
            found = pick.segment(points, det.point.xyz, PickConfig(), seed=seed)
            pred = np.zeros(len(seg), dtype=bool)
            pred[found.object_idx] = True
            assert (pred & truth).sum() / (pred | truth).sum() >= 0.8, obj.label
            a, b, c, d = found.plane
            assert abs(-d / c - world.table.top_z) < 0.002
            checked += 1
        assert checked >= 3


def test_sim_flat_grasp_is_on_each_handle() -> None:
    with _world("cutlery", 0) as world:
        perception = CameraPerception(world.camera, world.detector, rng=np.random.default_rng(0))
        for obj in world.objects.values():
            if obj.spec.grasp != "flat":
                continue
            job = perception.flat_grasp(obj.label, 10)
            while job.poll() is JobStatus.RUNNING:
                pass
            assert job.poll() is JobStatus.SUCCEEDED, job.failure
            grasp = job.result().matrix()
            local = np.linalg.inv(obj.pose().matrix()) @ np.append(grasp[:3, 3], 1.0)
            handle = obj.spec.parts[0]  # the library's cutlery: part 0 is the handle, long axis +x
            assert abs(local[0] - handle.position[0]) <= handle.size[0] / 2, obj.label
            assert abs(local[1]) <= handle.size[1] / 2 + 0.004, obj.label
            assert abs(local[2] + obj.spec.dimensions[2] / 2 - 0.003) < 0.002  # 3 mm above the table
            long_axis = obj.pose().matrix()[:3, 0]
            assert abs(grasp[:3, 1] @ long_axis) < 0.05  # fingers close across the handle


def test_sim_place_point_is_clear_of_every_object() -> None:
    radius, clearance = 0.04, 0.03
    with _world("clutter", 2) as world:
        perception = CameraPerception(world.camera, world.detector, rng=np.random.default_rng(0))
        job = perception.place_cloud(PlaceRequest())
        assert poll_settled(job) is JobStatus.SUCCEEDED
        plane = job.result()
        assert abs(plane.height - world.table.top_z) < 0.002
        request = PlaceRequest(object_radius=radius, clearance=clearance)
        for p in heatmap.place_points(plane, request, perception.config.heatmap, 3):
            assert world.table.contains(p.xyz[0], p.xyz[1], margin=radius)
            for obj in world.objects.values():
                gap = math.dist(p.xyz[:2], obj.pose().position[:2]) - scenes.footprint_radius(obj.spec)
                assert gap >= radius + clearance - 0.005, obj.label  # footprint circles are conservative


@pytest.mark.slow
def test_sim_cluster_recovery_over_200_scenes() -> None:
    ious = np.array(sim_recovery(200, 0))
    assert np.mean(ious >= 0.8) >= 0.99, (len(ious), np.sort(ious)[:10])


def _handle_hit(world, perception, obj) -> bool:
    job = perception.flat_grasp(obj.label, 10)
    while job.poll() is JobStatus.RUNNING:
        pass
    if job.poll() is not JobStatus.SUCCEEDED:
        return False
    local = np.linalg.inv(obj.pose().matrix()) @ np.append(job.result().matrix()[:3, 3], 1.0)
    handle = obj.spec.parts[0]
    return abs(local[0] - handle.position[0]) <= handle.size[0] / 2 and abs(local[1]) <= handle.size[1] / 2 + 0.004


@pytest.mark.slow
def test_sim_flat_grasp_finds_the_handle_in_95_percent_of_seeded_poses() -> None:
    from frida_bt.errors import UsageError

    hits = []
    for seed in range(24):
        try:
            world = _world("cutlery", seed)
        except UsageError:  # the scene generator found no room for this seed: not a perception case
            continue
        with world:
            perception = CameraPerception(world.camera, world.detector, rng=np.random.default_rng(seed))
            hits += [_handle_hit(world, perception, o) for o in world.objects.values() if o.spec.grasp == "flat"]
    assert len(hits) >= 57 and np.mean(hits) >= 0.95, (len(hits), sum(hits))
