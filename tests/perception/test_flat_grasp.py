"""Flat (cutlery) and rim grasp estimates on ray-cast frames, and CameraPerception end to end."""

from __future__ import annotations

import math

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import poll_settled
from frida_bt.backends.perception import flat_grasp
from frida_bt.backends.perception import synthetic as syn
from frida_bt.backends.perception.camera_perception import CameraPerception
from frida_bt.backends.perception.config import FlatConfig
from frida_bt.backends.perception.synthetic_camera import LabelDetector, SyntheticCamera
from frida_bt.types import Code, Point, PlaceRequest

pytestmark = pytest.mark.sim


def _cutlery_camera(kind: str, seed: int, intrinsics) -> tuple[SyntheticCamera, tuple[float, float], float]:
    rng = np.random.default_rng(seed)
    x, y, yaw = rng.uniform(-0.15, 0.15), rng.uniform(-0.65, -0.5), rng.uniform(0, 2 * math.pi)
    boxes, handle = syn.cutlery(kind, 1, x, y, yaw)
    eye = (x + rng.uniform(-0.08, 0.08), y + rng.uniform(0.15, 0.3), rng.uniform(0.35, 0.5))
    camera = SyntheticCamera(syn.Scene(boxes), syn.look_at(eye, (x, y, 0.0)), intrinsics, rng, noise=0.0005)
    return camera, handle, yaw


def _on_handle(position: np.ndarray, handle: tuple[float, float], yaw: float, kind: str) -> bool:
    length, width = syn.CUTLERY[kind][:2]
    u = np.array([math.cos(yaw), math.sin(yaw)])
    off = position[:2] - np.array(handle)
    return abs(off @ u) <= length / 2 and abs(off @ [-u[1], u[0]]) <= width / 2 + 0.004


@pytest.mark.parametrize("kind", ["fork", "knife", "spoon"])
def test_flat_estimate_lands_on_the_handle(kind: str) -> None:
    intr = syn.zed_intrinsics(640, 360)
    hits = 0
    for seed in range(20):
        camera, handle, yaw = _cutlery_camera(kind, seed, intr)
        frame = camera.capture()
        est = flat_grasp.estimate_flat(frame, LabelDetector({kind: 1}).detect(frame, kind), FlatConfig(), seed)
        hits += _on_handle(est.position, handle, yaw, kind)
        assert abs(abs(est.axis @ [math.cos(yaw), math.sin(yaw)]) - 1.0) < 0.01  # along the long axis
        assert est.position[2] == pytest.approx(0.003, abs=0.0015)  # table + 3 mm
    assert hits >= 19  # >= 95 %


def test_averaged_pose_approaches_down_and_closes_across_the_handle() -> None:
    camera, handle, yaw = _cutlery_camera("spoon", 3, syn.zed_intrinsics(640, 360))
    perception = CameraPerception(camera, LabelDetector({"spoon": 1}, miss_every=4), rng=np.random.default_rng(0))
    job = perception.flat_grasp("spoon", 10)
    polls = 0
    while poll_settled(job) is JobStatus.RUNNING:  # a frame's compute Job started, finished and taken
        polls += 1
    assert job.poll() is JobStatus.SUCCEEDED
    assert camera.captures >= 13 and polls == camera.captures - 1  # one frame per settled poll; misses skipped
    m = job.result().matrix()
    assert np.allclose(m[:3, 2], [0, 0, -1], atol=1e-9)  # +z of the grasp frame is the approach: down
    u = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    assert abs(m[:3, 1] @ u) < 0.01  # the closing axis is across the handle
    assert _on_handle(m[:3, 3], handle, yaw, "spoon")


def test_a_round_plate_is_rejected_not_elongated() -> None:
    rng = np.random.default_rng(0)
    plate = syn.Scene((syn.Cylinder(1, 0.0, -0.6, 0.11, 0.015),))
    camera = SyntheticCamera(plate, syn.look_at((0.0, -0.3, 0.5), (0.0, -0.6, 0.0)), syn.zed_intrinsics(640, 360), rng)
    job = CameraPerception(camera, LabelDetector({"plate": 1})).flat_grasp("plate", 10)
    while job.poll() is JobStatus.RUNNING:
        pass
    assert job.poll() is JobStatus.FAILED
    assert job.failure.code == Code.NOT_ELONGATED and "not elongated" in job.failure.message
    assert camera.captures == 3  # a shape fault does not go away with more frames


def test_unseen_label_fails_object_not_found() -> None:
    camera, _, _ = _cutlery_camera("fork", 0, syn.zed_intrinsics(320, 180))
    perception = CameraPerception(camera, LabelDetector({"fork": 1}))
    detect = perception.detect("bottle")
    assert poll_settled(detect) is JobStatus.FAILED and detect.failure.code == Code.OBJECT_NOT_FOUND
    flat = perception.flat_grasp("bottle", 2)
    while flat.poll() is JobStatus.RUNNING:
        pass
    assert flat.failure.code == Code.OBJECT_NOT_FOUND and camera.captures == 1 + 2 * 3


def test_rim_grasp_is_on_the_near_rim_with_a_radial_closing_axis() -> None:
    bowl = syn.Cylinder(1, 0.05, -0.62, 0.08, 0.065)
    rng = np.random.default_rng(1)
    camera = SyntheticCamera(syn.Scene((bowl,)), syn.look_at((0.0, -0.3, 0.5), (0.05, -0.62, 0.0)),
                             syn.zed_intrinsics(640, 360), rng, noise=0.0005)
    job = CameraPerception(camera, LabelDetector({"bowl": 1})).rim_grasp("bowl", 10)
    while job.poll() is JobStatus.RUNNING:
        pass
    m = job.result().matrix()
    rim = m[:3, 3]
    assert math.hypot(rim[0] - bowl.x, rim[1] - bowl.y) == pytest.approx(bowl.radius, abs=0.012)
    assert rim[2] == pytest.approx(bowl.height, abs=0.005)
    assert math.hypot(*rim[:2]) < math.hypot(bowl.x, bowl.y)  # the side nearest the robot
    radial = np.array([rim[0] - bowl.x, rim[1] - bowl.y, 0.0])
    assert abs(m[:3, 1] @ radial / np.linalg.norm(radial)) > 0.97 and np.allclose(m[:3, 2], [0, 0, -1])


def test_camera_perception_pick_and_place_clouds() -> None:
    rng = np.random.default_rng(5)
    scene, _ = syn.tabletop_scene(rng, distractors=2, gap=0.02)
    t = scene.shapes[0]
    camera = SyntheticCamera(scene, syn.look_at(syn.TABLE_STARE_EYE, (t.x, t.y, 0.0)),
                             syn.zed_intrinsics(640, 360), rng, noise=0.001)
    perception = CameraPerception(camera, LabelDetector({"can": 1}), rng=np.random.default_rng(0))
    det = perception.detect("can")
    assert poll_settled(det) is JobStatus.SUCCEEDED
    job = perception.pick_cloud("can", det.result().point)
    assert poll_settled(job) is JobStatus.SUCCEEDED
    cluster = job.result()
    assert cluster.label == "can" and cluster.primitives[1].id == "can"
    assert math.dist(cluster.centroid[:2], (t.x, t.y)) < syn.footprint_radius(t)
    place = perception.place_cloud(PlaceRequest(table_height=0.0, table_height_tolerance=0.05))
    assert poll_settled(place) is JobStatus.SUCCEEDED
    plane = place.result()
    assert abs(plane.height) < 0.002 and plane.obstacles is not None and len(plane.obstacles) > 50
    far = perception.pick_cloud("can", Point((0.6, -1.2, 0.0)))
    assert poll_settled(far) is JobStatus.FAILED and far.failure.code == Code.NO_CLUSTER


def test_same_generator_seed_gives_the_same_answers_and_threads_are_set() -> None:
    import open3d as o3d

    from frida_bt.backends.perception.config import PerceptionConfig

    scene, _ = syn.tabletop_scene(np.random.default_rng(9), distractors=2, gap=0.02)
    t = scene.shapes[0]
    results = []
    for _ in range(2):
        camera = SyntheticCamera(scene, syn.look_at(syn.TABLE_STARE_EYE, (t.x, t.y, 0.0)),
                                 syn.zed_intrinsics(480, 270), np.random.default_rng(3), noise=0.002)
        perception = CameraPerception(camera, LabelDetector({"obj": 1}), PerceptionConfig(threads=1),
                                      rng=np.random.default_rng(42))
        assert o3d.utility.get_max_threads() == 1
        job = perception.pick_cloud("obj", Point((t.x, t.y, 0.03)))
        assert poll_settled(job) is JobStatus.SUCCEEDED
        results.append(job.result())
    assert results[0].plane == results[1].plane and np.array_equal(results[0].points, results[1].points)
    CameraPerception(camera, LabelDetector({}))  # back to the default two threads
    assert o3d.utility.get_max_threads() == 2
