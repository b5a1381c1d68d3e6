"""Heatmap placement: clear of obstacles, on the table, on the named side; FRIDA's defects fixed."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import poll_settled
from frida_bt.backends.perception import heatmap, place
from frida_bt.backends.perception import synthetic as syn
from frida_bt.backends.perception.config import HeatmapConfig, PlaceConfig
from frida_bt.errors import BackendError
from frida_bt.types import Code, PlaceRequest, PlaneCloud, Point

pytestmark = pytest.mark.sim

RADIUS, CLEARANCE = 0.04, 0.03


def _footprint_distance(xy: np.ndarray, shape: syn.Cylinder | syn.Box) -> float:
    """Distance from a point to the true footprint of a shape, metres (0 inside)."""
    if isinstance(shape, syn.Cylinder):
        return max(0.0, math.hypot(xy[0] - shape.x, xy[1] - shape.y) - shape.radius)
    c, s = math.cos(shape.yaw), math.sin(shape.yaw)
    dx, dy = xy[0] - shape.x, xy[1] - shape.y
    local = np.abs([c * dx + s * dy, -s * dx + c * dy]) - np.array(shape.size[:2]) / 2
    return float(np.linalg.norm(np.maximum(local, 0.0)))


def _plane(scene: syn.Scene, small, render_cloud, seed: int, eye=syn.TABLE_STARE_EYE) -> PlaneCloud:
    rng = np.random.default_rng(seed)
    camera = syn.look_at(eye, (0.0, -0.62, 0.0))
    points, _ = render_cloud(scene, camera, small, rng, noise=0.001)
    return place.plane_cloud(points, PlaceRequest(), PlaceConfig(), seed=seed)


def _flat_plane(x0=-0.4, x1=0.4, y0=-0.9, y1=-0.35, step=0.01) -> PlaneCloud:
    xs, ys = np.meshgrid(np.arange(x0, x1, step), np.arange(y0, y1, step))
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    return PlaneCloud(points=pts, plane=(0.0, 0.0, 1.0, 0.0), height=0.0, obstacles=np.zeros((0, 3)))


def _with_obstacle(plane: PlaneCloud, x: float, y: float, r: float) -> PlaneCloud:
    """Add a cylinder's visible points (top and wall) as obstacles and cut its footprint from the table."""
    a = np.linspace(0, 2 * np.pi, 60)
    wall = np.column_stack([x + r * np.cos(a), y + r * np.sin(a), np.full(60, 0.05)])
    keep = np.hypot(plane.points[:, 0] - x, plane.points[:, 1] - y) > r
    return PlaneCloud(plane.points[keep], plane.plane, plane.height, np.vstack([plane.obstacles, wall]))


def test_every_scene_point_is_on_the_table_and_clear_of_every_obstacle(small, render_cloud) -> None:
    for seed in range(12):
        scene, _ = syn.tabletop_scene(np.random.default_rng(seed), distractors=5, gap=0.03)
        plane = _plane(scene, small, render_cloud, seed)
        request = PlaceRequest(object_radius=RADIUS, clearance=CLEARANCE)
        points = heatmap.place_points(plane, request, HeatmapConfig(), 5)
        x0, y0, x1, y1 = scene.table
        for p in points:
            assert x0 + RADIUS <= p.xyz[0] <= x1 - RADIUS and y0 + RADIUS <= p.xyz[1] <= y1 - RADIUS
            assert abs(p.xyz[2]) < 0.002
            for shape in scene.shapes:
                assert _footprint_distance(np.array(p.xyz[:2]), shape) >= RADIUS + CLEARANCE, (seed, p, shape)


@pytest.mark.parametrize("side,axis,sign", [("front", 1, -1), ("back", 1, +1), ("left", 0, +1), ("right", 0, -1)])
def test_each_side_request_lands_on_the_named_side(side: str, axis: int, sign: int) -> None:
    """The sim's link_base has the robot facing -y: front is -y, and (REP-103) left is +x."""
    ref = (0.0, -0.62)
    plane = _with_obstacle(_flat_plane(), *ref, 0.035)
    request = PlaceRequest(close_point=Point((*ref, 0.05)), side=side, object_radius=RADIUS, clearance=CLEARANCE)
    best = heatmap.place_points(plane, request, HeatmapConfig(), 1)[0]
    offset = np.subtract(best.xyz[:2], ref)
    assert sign * offset[axis] > abs(offset[1 - axis]), (side, offset)  # within 45 deg of the named direction
    assert np.linalg.norm(offset) <= 0.035 + RADIUS + CLEARANCE + 0.1  # and close by, not anywhere


def test_fridas_side_weight_favoured_the_opposite_side_ours_does_not() -> None:
    """FRIDA weights close_by cells by 1 - (d/0.3)(1 + cos theta): highest where theta = pi."""
    def frida(d: float, theta: float) -> float:
        return max(0.0, 1.0 - (d / 0.3) * (1.0 + math.cos(theta)))

    assert frida(0.1, math.pi) > frida(0.1, 0.0)  # the defect: the opposite side wins
    grid = heatmap.Grid(np.array([[-0.3, -0.3], [0.3, 0.3]]), 0.015, 0)
    w = heatmap._reference_weight(grid, np.zeros(2), "front", HeatmapConfig(forward_yaw=0.0))
    i_front = np.unravel_index(np.argmin(np.linalg.norm(grid.centres - [0.1, 0.0], axis=-1)), w.shape)
    i_back = np.unravel_index(np.argmin(np.linalg.norm(grid.centres - [-0.1, 0.0], axis=-1)), w.shape)
    assert w[i_front] > 0.5 and w[i_back] == 0.0


def test_left_is_plus_y_of_base_link_under_rep103() -> None:
    """FRIDA mapped left to -y; in a base_link cloud (forward_yaw 0) left must be +y."""
    assert np.allclose(heatmap.side_direction("left", 0.0), [0.0, 1.0])
    assert np.allclose(heatmap.side_direction("right", 0.0), [0.0, -1.0])
    assert np.allclose(heatmap.side_direction("front", 0.0), [1.0, 0.0])
    plane = PlaneCloud(_flat_plane(-0.35, 0.35, -0.35, 0.35).points + [0.6, 0.0, 0.0], (0, 0, 1.0, 0), 0.0,
                       np.zeros((0, 3)))
    config = HeatmapConfig(forward_yaw=0.0, max_distance=1.2)
    best = heatmap.place_points(plane, PlaceRequest(close_point=Point((0.6, 0.0, 0.0)), side="left"), config, 1)[0]
    assert best.xyz[1] > abs(best.xyz[0] - 0.6)


def test_close_to_is_honoured_not_dropped() -> None:
    plane = _flat_plane()
    with pytest.raises(BackendError) as e:  # FRIDA silently lost close_to; a missing point is an error here
        heatmap.place_points(plane, PlaceRequest(close_to="cup"), HeatmapConfig(), 1)
    assert e.value.failure.code == Code.MISSING_INPUT and "cup" in e.value.failure.message
    for side in ("left", "sideways"):
        with pytest.raises(BackendError) as e:
            heatmap.place_points(plane, PlaceRequest(side=side, close_point=None if side == "left" else Point(
                (0.0, -0.6, 0.0))), HeatmapConfig(), 1)
        assert e.value.failure.code == Code.MISSING_INPUT
    cup = (0.3, -0.8)
    near = heatmap.place_points(_with_obstacle(plane, *cup, 0.04),
                                PlaceRequest(close_to="cup", close_point=Point((*cup, 0.05))), HeatmapConfig(), 1)[0]
    anywhere = heatmap.place_points(_with_obstacle(plane, *cup, 0.04), PlaceRequest(), HeatmapConfig(), 1)[0]
    assert math.dist(near.xyz[:2], cup) < 0.3 < math.dist(anywhere.xyz[:2], cup)


def test_special_request_accepts_fridas_both_key_names() -> None:
    assert heatmap.parse_special_request('{"request":"close_by","object":"cup","position":"left"}') == ("cup", "left")
    assert heatmap.parse_special_request('{"request":"close_by","object":"cup","location":"left"}') == ("cup", "left")
    assert heatmap.parse_special_request('{"object":"cup"}') == ("cup", "close")
    assert heatmap.parse_special_request("") == ("", "")
    for bad in ('{"object":"cup","position":"left","location":"right"}', '{"position":"up"}', "not json"):
        with pytest.raises(BackendError) as e:
            heatmap.parse_special_request(bad)
        assert e.value.failure.code == Code.MISSING_INPUT


def test_ranked_candidates_are_separated_free_and_prefer_closest_ranks_near_first() -> None:
    plane = _with_obstacle(_flat_plane(), 0.0, -0.5, 0.04)
    config = HeatmapConfig()
    points = heatmap.place_points(plane, PlaceRequest(object_radius=RADIUS, clearance=CLEARANCE), config, 6)
    assert len(points) == 6
    xy = np.array([p.xyz[:2] for p in points])
    gaps = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.eye(6)
    assert gaps.min() >= config.min_separation - 1e-9
    assert np.all(np.hypot(xy[:, 0], xy[:, 1] + 0.5) >= 0.04 + RADIUS + CLEARANCE)
    far = heatmap.place_points(plane, PlaceRequest(prefer_closest=False), config, 1)[0]
    assert np.hypot(*points[0].xyz[:2]) < np.hypot(*far.xyz[:2])


def test_a_full_table_fails_no_place_point() -> None:
    with pytest.raises(BackendError) as e:
        heatmap.place_points(_flat_plane(-0.05, 0.05, -0.6, -0.5), PlaceRequest(object_radius=0.08), HeatmapConfig(), 1)
    assert e.value.failure.code == Code.NO_PLACE_POINT


def test_placing_backend_jobs_and_snap() -> None:
    plane = _flat_plane()
    placing = heatmap.HeatmapPlacing()
    job = placing.place_points(plane, PlaceRequest(), 3)
    assert poll_settled(job) is JobStatus.SUCCEEDED and len(job.result()) == 3
    bumped = PlaneCloud(plane.points + [0, 0, 0.012], (0.0, 0.0, 1.0, -0.01), 0.01, None)
    snapped = placing.snap_to_plane(Point((0.1, -0.6, 0.3)), bumped)
    assert poll_settled(snapped) is JobStatus.SUCCEEDED
    assert snapped.result().xyz == pytest.approx((0.1, -0.6, 0.012))  # local points win over the plane fit
    off = placing.snap_to_plane(Point((2.0, 2.0, 0.3)), bumped)
    assert poll_settled(off) is JobStatus.SUCCEEDED and off.result().xyz[2] == pytest.approx(0.01)  # plane equation


def _hand_behind(reach: float, low: float) -> tuple[tuple[float, float, float], ...]:
    """A hand held from the side: a slab from the place point back ``reach`` along +y, ``low`` up."""
    return tuple((x, y, z) for x in np.linspace(-0.04, 0.04, 5) for y in np.linspace(0.0, reach, 10)
                 for z in (low, low + 0.05))


def test_no_obstacle_as_tall_as_the_hand_stands_under_it() -> None:
    # a 5 cm tall neighbour; a hand reaching 18 cm behind the place point, from 3 cm up
    plane = _with_obstacle(_flat_plane(), 0.0, -0.55, 0.03)
    request = PlaceRequest(object_radius=RADIUS, clearance=CLEARANCE, prefer_closest=False)
    grid, free = heatmap.score_map(plane, request, HeatmapConfig())
    grid, handed = heatmap.score_map(plane, replace(request, hand=_hand_behind(0.18, 0.03)), HeatmapConfig())
    centres = grid.centres
    ahead = (np.abs(centres[..., 0]) < 0.02) & (centres[..., 1] < -0.55 - 0.03 - RADIUS - CLEARANCE - 0.02) \
        & (centres[..., 1] > -0.55 - 0.18)
    assert (free[ahead] > 0).any()  # the object alone fits in front of the neighbour...
    assert not (handed[ahead] > 0).any()  # ...but the hand behind it would come down on it
    # a hand above the neighbour's top misses it: nothing more is blocked than without a hand
    _, high = heatmap.score_map(plane, replace(request, hand=_hand_behind(0.18, 0.08)), HeatmapConfig())
    assert np.array_equal(high > 0, free > 0)
