"""GpdGrasping on synthetic clusters: frame convention, antipodality, table, ranking, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import poll_settled
from frida_bt.backends.grasping import gpd as gpd_mod
from frida_bt.backends.grasping.frames import signed_height
from frida_bt.backends.grasping.gpd import GpdGrasping
from frida_bt.backends.grasping.hand import SIM_HAND
from frida_bt.backends.grasping.synthetic import make_cluster
from frida_bt.types import Code, FailureKind

pytestmark = pytest.mark.sim  # open3d normals


def _generator(seed: int = 0) -> GpdGrasping:
    return GpdGrasping(rng=np.random.default_rng(seed), time_budget_s=30.0)


def test_grasps_follow_the_gripper_grasp_frame_convention(can_cluster) -> None:
    grasps = _generator().compute(can_cluster, "frontal", 10)
    assert 1 <= len(grasps) <= 10
    centre = np.array([0.0, -0.45])
    for g in grasps:
        m = g.pose.matrix()
        rot = m[:3, :3]
        np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-9)
        assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-9)
        # +z is the approach, pointing from the hand into the object ...
        np.testing.assert_allclose(g.approach, rot[:, 2], atol=1e-9)
        to_axis = np.append(centre - m[:2, 3], 0.0)
        assert float(rot[:, 2] @ to_axis) > -0.01
        # ... +y is the closing axis: across the can, perpendicular to its vertical axis,
        assert abs(rot[2, 1]) < 0.2
        # and the origin (pad centre) lies inside the can's outline, within the pads.
        assert np.linalg.norm(m[:2, 3] - centre) < 0.033 + 0.005
        assert g.width == pytest.approx(0.066, abs=0.006)
        assert g.config == "frontal"


def test_box_grasps_are_antipodal_across_opposite_faces(box_cluster) -> None:
    gen = _generator()
    grasps = gen.compute(box_cluster, "top", 20)
    cone = gen.config("top").friction_cone
    yaw = 0.3
    narrow = np.array([np.cos(yaw), np.sin(yaw), 0.0])  # the 5 cm faces' normal (9 cm exceeds the aperture)
    assert len(grasps) >= 5
    for g in grasps:
        cos = abs(g.pose.matrix()[:3, 1] @ narrow)
        assert cos >= np.cos(cone)  # inside the friction cone of both faces
        # Between the faces: their distance along the closing axis, widened by the tilted
        # faces' spread across the 34 mm finger slab.
        tan = np.sqrt(1.0 - cos * cos) / cos
        assert 0.048 <= g.width <= 0.05 / cos + 2 * SIM_HAND.finger_half_x * tan + 0.003
    best = grasps[0].pose.matrix()[:3, 1]
    assert abs(best @ narrow) >= np.cos(np.radians(10.0))


def test_no_valid_candidate_penetrates_the_table(can_cluster) -> None:
    gen = _generator()
    found = gen.search(can_cluster, gen.config("frontal"))
    assert len(found.score) >= 20
    corners = SIM_HAND.box_corners(tip=SIM_HAND.tip_closed)  # the farthest the tips ever reach
    world = found.position[:, None, :] + np.einsum("cij,bj->cbi", found.rotation, corners)
    heights = signed_height(world.reshape(-1, 3), can_cluster.plane)
    assert heights.min() >= gen.config("frontal").table_clearance - 1e-9


def test_no_candidate_touches_an_obstacle_point(can_cluster) -> None:
    # A 5 cm high wall of points 8 mm beside the can on the +x side: no hand may overlap it.
    rng = np.random.default_rng(9)
    wall = np.column_stack([np.full(800, 0.033 + 0.008), rng.uniform(-0.5, -0.4, 800), rng.uniform(0.0, 0.05, 800)])
    cluster = type(can_cluster)("can", can_cluster.points, can_cluster.plane, wall, scene_points=None)
    gen = _generator()
    found = gen.search(cluster, gen.config("top"))
    assert len(found.score) >= 20
    for rot, pos in zip(found.rotation, found.position):
        local = (wall - pos) @ rot
        for half_x, y_lo, y_hi, front in SIM_HAND.profiles():
            inside = (np.abs(local[:, 0]) < half_x) & (np.abs(local[:, 1]) >= y_lo) & (np.abs(local[:, 1]) < y_hi)
            assert not np.any(inside & (local[:, 2] <= front))


def test_grasps_are_ranked_distinct_and_scored(can_cluster) -> None:
    grasps = _generator().compute(can_cluster, "top", 8)
    scores = [g.score for g in grasps]
    assert scores == sorted(scores, reverse=True)
    assert all(0.0 < s <= 1.0 for s in scores)
    positions = np.array([g.pose.position for g in grasps])
    assert len({tuple(np.round(p, 4)) for p in positions}) == len(grasps)


def test_same_seed_gives_the_same_list(can_cluster) -> None:
    a = _generator(7).compute(can_cluster, "frontal", 10)
    b = _generator(7).compute(can_cluster, "frontal", 10)
    assert a == b
    c = _generator(8).compute(can_cluster, "frontal", 10)
    assert c != a


def test_too_wide_an_object_fails_with_no_grasp() -> None:
    ball = make_cluster("sphere", (0.06,), (0.0, -0.45), np.random.default_rng(0), label="ball")
    job = _generator().grasps(ball, "top", 5)
    assert poll_settled(job) is JobStatus.FAILED
    assert job.failure.kind is FailureKind.PERCEPTION
    assert job.failure.code == Code.NO_GRASP
    assert "'ball'" in job.failure.message and "config 'top'" in job.failure.message


def test_unknown_config_names_the_known_ones(can_cluster) -> None:
    job = _generator().grasps(can_cluster, "sideways", 5)
    assert poll_settled(job) is JobStatus.FAILED
    assert job.failure.message == "unknown grasp config 'sideways'; known: frontal, low, shelf, top"


def test_time_budget_stops_after_the_first_chunk(can_cluster) -> None:
    gen = GpdGrasping(rng=np.random.default_rng(0), time_budget_s=0.0)
    grasps = gen.compute(can_cluster, "frontal", 5)
    assert len(grasps) > 0
    assert gen.last_stats["samples_used"] == gpd_mod.SAMPLES_PER_CHUNK < gen.last_stats["samples"]


def test_reach_function_reorders_and_drops_unreachable(can_cluster) -> None:
    plain = _generator().compute(can_cluster, "frontal", 5)
    cut = float(np.median([g.approach[0] for g in plain]))

    def reach(poses: np.ndarray) -> np.ndarray:  # pretend only approaches from the arm's right side reach
        return (poses[:, 0, 2] > cut).astype(float)

    gen = GpdGrasping(rng=np.random.default_rng(0), time_budget_s=30.0, reach=reach)
    grasps = gen.compute(can_cluster, "frontal", 5)
    assert grasps and all(g.approach[0] > cut for g in grasps)
    assert grasps != plain
