"""The sim Detector: label -> 3-D point from mask and depth, nearest first, seeded misses and false positives."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.sim.detector import DetectorNoise
from frida_bt.backends.sim.world import SimConfig, SimWorld

pytestmark = pytest.mark.sim

SCENE = {"name": "two_cans", "objects": [{"kind": "bottle", "x": -0.12, "y": -0.45, "yaw": 0.0},
                                         {"kind": "can", "x": 0.12, "y": -0.50, "yaw": 0.0},
                                         {"kind": "can", "x": 0.0, "y": -0.36, "yaw": 0.0}]}


@pytest.fixture(scope="module")
def world():
    w = SimWorld(SimConfig(scene=SCENE, seed=0, camera_width=320, camera_height=240))
    yield w
    w.close()


def test_detection_point_lies_on_the_object_surface_and_bbox_covers_it(world) -> None:
    frame = world.camera.capture()
    det = world.detector.detect(frame, "bottle")
    assert det is not None and det.label == "bottle" and det.point.frame == "link_base"
    centre = np.array(world.objects["bottle"].pose().position)
    offset = np.array(det.point.xyz) - centre
    # The visible surface faces the camera: within the radius in xy, inside the height in z.
    assert np.hypot(offset[0], offset[1]) <= 0.0325 + 0.002
    assert abs(offset[2]) < 0.1
    u_min, v_min, u_max, v_max = det.bbox
    k, cam = frame.intrinsics, np.linalg.inv(frame.camera_pose.matrix())
    p = cam @ np.append(centre, 1.0)
    assert u_min <= k.fx * p[0] / p[2] + k.cx <= u_max and v_min <= k.fy * p[1] / p[2] + k.cy <= v_max
    assert 0.5 < det.score <= 1.0


def test_the_nearest_of_two_cans_is_returned(world) -> None:
    det = world.detector.detect(world.camera.capture(), "can")
    assert det is not None
    near = np.array(world.objects["can_2"].pose().position)
    assert np.hypot(*(np.array(det.point.xyz) - near)[:2]) < 0.04


def test_an_absent_label_gives_none(world) -> None:
    assert world.detector.detect(world.camera.capture(), "mug") is None


def test_misses_and_false_positives_are_seeded() -> None:
    def run(seed: int, noise: DetectorNoise) -> list:
        with SimWorld(SimConfig(scene=SCENE, seed=seed, camera_width=160, camera_height=120,
                                detector_noise=noise)) as w:
            frame = w.camera.capture()
            return [w.detector.detect(frame, "bottle") for _ in range(40)]

    misses = run(5, DetectorNoise(miss_rate=0.5))
    assert 10 <= sum(d is None for d in misses) <= 30
    assert [d is None for d in misses] == [d is None for d in run(5, DetectorNoise(miss_rate=0.5))]
    wrong = run(5, DetectorNoise(false_positive_rate=1.0))
    assert all(d is not None and d.label == "bottle" and d.score < 0.7 for d in wrong)
    assert all(np.hypot(*np.subtract(d.point.xyz, (-0.12, -0.45, 0.1))[:2]) > 0.05 for d in wrong)
