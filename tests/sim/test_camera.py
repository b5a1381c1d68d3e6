"""The eye-in-hand camera: mount, deprojection against ray-cast ground truth, self-filter, noise knobs."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.sim.camera import CameraNoise
from frida_bt.backends.sim.scenes import DEFAULT_AREA
from frida_bt.backends.sim.world import SimConfig, SimWorld

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def world():
    w = SimWorld(SimConfig(scene="default", seed=1, camera_width=640, camera_height=480))
    yield w
    w.close()


def ray_cast_truth(world: SimWorld, frame, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the exact surface point and body hit by the ray through each (row, col) pixel."""
    k, m = frame.intrinsics, frame.camera_pose.matrix()
    v, u = pixels[:, 0], pixels[:, 1]
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones(len(u))], axis=1) @ m[:3, :3].T
    rays /= np.linalg.norm(rays, axis=1)[:, None]
    origin = m[:3, 3]
    hits = []
    for s in range(0, len(rays), 4000):
        chunk = rays[s:s + 4000]
        hits += world.p.rayTestBatch([origin.tolist()] * len(chunk), (origin + 5.0 * chunk).tolist(),
                                     physicsClientId=world.client)
    return np.array([h[3] for h in hits]), np.array([h[0] for h in hits])


def test_deprojected_cloud_matches_ray_cast_truth_within_3_mm_p95(world) -> None:
    frame = world.camera.capture()
    valid = np.isfinite(frame.depth) & (frame.segmentation != world.robot.body)
    pixels = np.argwhere(valid)
    pixels = pixels[np.random.default_rng(0).choice(len(pixels), 8000, replace=False)]
    truth, bodies = ray_cast_truth(world, frame, pixels)
    mask = np.zeros_like(valid)
    mask[pixels[:, 0], pixels[:, 1]] = True
    # deproject() returns points in row-major pixel order; match them to the sampled pixels.
    order = np.lexsort((pixels[:, 1], pixels[:, 0]))
    points = world.camera.deproject(frame, mask)
    error = np.linalg.norm(points - truth[order], axis=1)
    assert np.percentile(error, 95) <= 0.003
    objects = np.isin(bodies[order], [o.body_id for o in world.objects.values()])
    assert objects.sum() > 200
    assert np.percentile(error[objects], 95) <= 0.003


def test_point_cloud_is_in_link_base_with_the_table_at_its_height_and_no_robot(world) -> None:
    frame = world.camera.capture()
    cloud = world.camera.point_cloud(frame)
    assert cloud.dtype == np.float64 and cloud.shape[1] == 3
    expected = np.isfinite(frame.depth) & (frame.segmentation != world.robot.body)
    assert len(cloud) == int(expected.sum())
    table = frame.segmentation == world.table.body_id
    table_points = world.camera.deproject(frame, table)
    assert np.median(np.abs(table_points[:, 2] - world.table.top_z)) < 0.0005
    assert np.isnan(frame.depth[frame.segmentation < 0]).all()  # background is invalid, never a far plane


def test_table_stare_sees_the_whole_object_area(world) -> None:
    k = world.camera.intrinsics
    camera = np.linalg.inv(world.camera.pose_matrix())
    for x in DEFAULT_AREA["x"]:
        for y in DEFAULT_AREA["y"]:
            p = camera @ np.array([x, y, world.table.top_z, 1.0])
            u, v = k.fx * p[0] / p[2] + k.cx, k.fy * p[1] / p[2] + k.cy
            assert p[2] > 0 and 0 <= u < k.width and 0 <= v < k.height, (x, y, u, v)
    frame = world.camera.capture()
    seen = set(np.unique(frame.segmentation).tolist())
    assert {o.body_id for o in world.objects.values()} <= seen


def test_camera_hangs_below_the_wrist_looking_forward_and_down(world) -> None:
    pose = world.frame_pose("camera_optical").matrix()
    eef = world.frame_pose("link_eef").matrix()
    forward = pose[:3, 2]
    assert forward[1] < -0.7 and forward[2] < -0.4  # towards the table (-y) and down
    # FRIDA's chain: gripper at z +0.046 with yaw 225 deg, ZED at (0, -0.096, -0.005) on it.
    local = (np.linalg.inv(eef) @ pose)[:3, 3]
    np.testing.assert_allclose(local, [-0.096 * np.sqrt(0.5), 0.096 * np.sqrt(0.5), 0.041], atol=1e-5)


@pytest.mark.parametrize("size", [(160, 120), (1280, 720)])
def test_intrinsics_hold_at_other_resolutions(size) -> None:
    with SimWorld(SimConfig(scene="default", seed=1, camera_width=size[0], camera_height=size[1])) as w:
        frame = w.camera.capture()
        assert frame.rgb.shape == (size[1], size[0], 3)
        assert frame.intrinsics.fx == pytest.approx(527.0 * size[0] / 1280.0)
        valid = np.argwhere(np.isfinite(frame.depth) & (frame.segmentation == w.table.body_id))
        pixels = valid[np.random.default_rng(1).choice(len(valid), 500, replace=False)]
        truth, _ = ray_cast_truth(w, frame, pixels)
        mask = np.zeros(frame.depth.shape, bool)
        mask[pixels[:, 0], pixels[:, 1]] = True
        order = np.lexsort((pixels[:, 1], pixels[:, 0]))
        error = np.linalg.norm(w.camera.deproject(frame, mask) - truth[order], axis=1)
        assert np.percentile(error, 95) <= 0.003


def test_depth_noise_and_dropout_follow_their_knobs_and_the_seed() -> None:
    noisy = CameraNoise(depth_noise=0.01, dropout=0.2)
    frames = []
    for seed in (3, 3):
        with SimWorld(SimConfig(scene="empty", seed=seed, camera_width=160, camera_height=120,
                                camera_noise=noisy)) as w:
            frames.append(w.camera.capture())
    with SimWorld(SimConfig(scene="empty", seed=3, camera_width=160, camera_height=120)) as w:
        clean = w.camera.capture()
    np.testing.assert_array_equal(frames[0].depth, frames[1].depth)
    table = np.isfinite(clean.depth)
    dropped = np.isnan(frames[0].depth[table]).mean()
    assert dropped == pytest.approx(0.2, abs=0.03)
    both = table & np.isfinite(frames[0].depth)
    relative = (frames[0].depth[both] - clean.depth[both]) / clean.depth[both] ** 2
    assert np.std(relative) == pytest.approx(0.01, rel=0.1)
