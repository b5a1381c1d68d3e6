"""Round trips of frida_bt values through FRIDA's ROS messages (no DDS: messages only)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("frida_interfaces.msg", reason="ROS 2 and the built frida_interfaces are not installed")

from sensor_msgs.msg import PointCloud2, PointField  # noqa: E402

from frida_bt.backends.ros2 import convert  # noqa: E402
from frida_bt.errors import BackendError  # noqa: E402
from frida_bt.types import (  # noqa: E402
    Code,
    CollisionObject,
    DescentResult,
    Detection,
    Failure,
    FailureKind,
    Grasp,
    PickResult,
    PlaceRequest,
    Point,
    Pose,
)

Q = (0.1, -0.2, 0.3, math.sqrt(1 - 0.14))


def test_pose_round_trip_keeps_link_base_values():
    pose = Pose((0.4, -0.25, 0.71), Q)
    msg = convert.pose_to_msg(pose)
    assert msg.header.frame_id == "link_base"
    back = convert.pose_from_msg(msg)
    assert back.position == pytest.approx(pose.position, abs=1e-12)
    assert back.orientation == pytest.approx(pose.orientation, abs=1e-12)


def test_base_link_pose_is_moved_by_fridas_arm_mount():
    # link_base's origin, given in base_link, is link_base's origin.
    msg = convert.pose_to_msg(convert.LINK_BASE_IN_BASE_LINK)
    back = convert.pose_from_msg(msg)
    assert back.frame == "link_base"
    assert back.position == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert back.orientation == pytest.approx((0.0, 0.0, 0.0, 1.0), abs=1e-12)
    # 1 m forward of the mobile base (+x of base_link) is -y of link_base (the arm is yawed +90 deg).
    p = convert.point_from_msg(convert.point_to_msg(Point((0.041 + 1.0, -0.004, 0.521), "base_link")))
    assert p.xyz == pytest.approx((0.0, -1.0, 0.0), abs=1e-12)


def test_camera_frame_is_refused_with_the_frame_named():
    msg = convert.point_to_msg(Point((0.0, 0.0, 0.8), "zed_left_camera_optical_frame"))
    with pytest.raises(convert.FrameError, match="zed_left_camera_optical_frame"):
        convert.point_from_msg(msg)


def test_unset_point_is_all_zero():
    assert convert.is_unset(convert.point_to_msg(None))
    assert not convert.is_unset(convert.point_to_msg(Point((0.0, 0.0, 0.1))))


def test_cloud_round_trip_is_float32_exact():
    rng = np.random.default_rng(4)
    pts = rng.uniform(-1, 1, size=(5000, 3))
    msg = convert.cloud_to_msg(pts)
    assert (msg.width, msg.height, msg.point_step) == (5000, 1, 12)
    assert [f.name for f in msg.fields] == ["x", "y", "z"]
    back = convert.cloud_from_msg(msg)
    assert back.dtype == np.float64 and back.shape == (5000, 3)
    np.testing.assert_array_equal(back, pts.astype(np.float32).astype(np.float64))


def test_empty_cloud_round_trip():
    back = convert.cloud_from_msg(convert.cloud_to_msg(np.zeros((0, 3))))
    assert back.shape == (0, 3)


def test_cloud_with_rgb_padding_organised_rows_and_nans():
    # A ZED-like layout: x y z pad rgb (20 bytes), 2 rows of 3, row padding of 4 bytes, one NaN point.
    pts = np.arange(18, dtype=np.float32).reshape(6, 3)
    pts[4] = np.nan
    step, row_step = 20, 3 * 20 + 4
    raw = np.zeros((2, row_step), dtype=np.uint8)
    rec = np.zeros((6, 5), dtype="<f4")
    rec[:, :3] = pts
    body = rec.view(np.uint8).reshape(2, 3 * step)
    raw[:, : 3 * step] = body
    msg = PointCloud2()
    msg.header.frame_id = "link_base"
    msg.height, msg.width, msg.point_step, msg.row_step = 2, 3, step, row_step
    msg.fields = [PointField(name=n, offset=o, datatype=PointField.FLOAT32, count=1)
                  for n, o in (("x", 0), ("y", 4), ("z", 8), ("rgb", 16))]
    msg.data = raw.tobytes()
    back = convert.cloud_from_msg(msg)
    expected = np.delete(pts, 4, axis=0).astype(np.float64)
    np.testing.assert_array_equal(back, expected)


def test_cloud_without_z_is_a_clear_error():
    msg = convert.cloud_to_msg(np.ones((2, 3)))
    msg.fields = msg.fields[:2]
    with pytest.raises(BackendError, match="missing \\['z'\\]"):
        convert.cloud_from_msg(msg)


def test_base_link_cloud_is_moved_to_link_base():
    msg = convert.cloud_to_msg(np.array([[0.041, -0.004, 0.521], [1.041, -0.004, 0.521]]), frame="base_link")
    np.testing.assert_allclose(convert.cloud_from_msg(msg), [[0, 0, 0], [0, -1, 0]], atol=1e-6)


@pytest.mark.parametrize("obj", [
    CollisionObject("table", "box", Pose((0.5, 0.0, 0.7), Q), (0.8, 1.2, 0.025)),
    CollisionObject("bottle_3", "sphere", Pose((0.5, 0.1, 0.8)), (0.015,)),
    CollisionObject("bottle", "cylinder", Pose((0.5, 0.1, 0.8)), (0.033, 0.21)),
])
def test_collision_object_round_trip(obj):
    msg = convert.collision_object_to_msg(obj)
    assert msg.type == obj.shape
    back = convert.collision_object_from_msg(msg)
    assert (back.id, back.shape) == (obj.id, obj.shape)
    assert back.dimensions == pytest.approx(obj.dimensions)
    assert back.pose.position == pytest.approx(obj.pose.position)
    assert back.pose.orientation == pytest.approx(obj.pose.orientation)


def test_cylinder_uses_fridas_x_radius_z_height():
    msg = convert.collision_object_to_msg(CollisionObject("c", "cylinder", Pose((0, 0, 0)), (0.03, 0.2)))
    assert (msg.dimensions.x, msg.dimensions.y, msg.dimensions.z) == pytest.approx((0.03, 0.0, 0.2))


def test_mesh_collision_object_is_refused():
    msg = convert.collision_object_to_msg(CollisionObject("c", "sphere", Pose((0, 0, 0)), (0.03,)))
    msg.type = "mesh"
    with pytest.raises(BackendError, match="mesh"):
        convert.collision_object_from_msg(msg)


def test_detection_round_trip():
    d = Detection("bottle", Point((0.45, -0.1, 0.82)), 0.87, (100, 40, 180, 200))
    back = convert.detection_from_msg(convert.detection_to_msg(d, label_id=39))
    assert back.label == "bottle" and back.bbox == d.bbox
    assert back.score == pytest.approx(0.87, abs=1e-6)
    assert back.point.xyz == pytest.approx(d.point.xyz)


def test_grasps_round_trip_ranked_with_approach_from_pose_z():
    down = (1.0, 0.0, 0.0, 0.0)  # 180 deg about x: +z points down
    grasps = (Grasp(Pose((0.5, 0, 0.8), down), 0.05, 0.4, (0, 0, -1), "top"),
              Grasp(Pose((0.5, 0, 0.9), down), 0.06, 0.9, (0, 0, -1), "top"))
    poses, scores = convert.grasps_to_msg(grasps)
    back = convert.grasps_from_msg(poses, scores, "top", widths=[0.05, 0.06])
    assert [g.score for g in back] == pytest.approx([0.9, 0.4])
    assert [g.width for g in back] == pytest.approx([0.06, 0.05])
    assert back[0].approach == pytest.approx((0.0, 0.0, -1.0))
    assert back[0].config == "top"


def test_grasp_scores_must_match_poses():
    poses, _ = convert.grasps_to_msg((Grasp(Pose((0, 0, 0)), 0.0, 1.0, (0, 0, 1)),))
    with pytest.raises(BackendError, match="1 grasp poses but 2 scores"):
        convert.grasps_from_msg(poses, [1.0, 0.5], "top")


def test_pick_result_round_trip():
    r = PickResult("can", Pose((0.5, 0.1, 0.8), Q), 0.75, 0.06, 0.12)
    back = convert.pick_result_from_msg(convert.pick_result_to_msg(r))
    assert back.object_name == "can"
    assert (back.grasp_score, back.object_pick_height, back.object_height) == pytest.approx((0.75, 0.06, 0.12))
    assert back.pick_pose.position == pytest.approx(r.pick_pose.position)


def test_place_request_round_trip_through_place_params_and_heatmap():
    req = PlaceRequest(table_height=0.75, table_height_tolerance=0.05, close_to="cup", side="left",
                       prefer_closest=False, clearance=0.02, object_radius=0.035, hand=((0.0, 0.01, 0.1),))
    back = convert.place_request_from_msg(convert.place_params_to_msg(req))
    assert back == PlaceRequest(table_height=pytest.approx(0.75), table_height_tolerance=pytest.approx(0.05),
                                close_to="cup", side="left", prefer_closest=False, clearance=0.02,
                                object_radius=0.035, hand=((0.0, 0.01, 0.1),))


def test_special_request_keeps_fridas_close_by_keys():
    import json

    data = json.loads(convert.special_request(PlaceRequest(close_to="cup", side="front")))
    assert (data["request"], data["object"], data["position"]) == ("close_by", "cup", "front")


def test_plane_from_points_recovers_a_tilted_plane():
    rng = np.random.default_rng(1)
    xy = rng.uniform(-0.3, 0.3, size=(400, 2))
    z = 0.7 + 0.02 * xy[:, 0]
    a, b, c, d = convert.plane_from_points(np.column_stack([xy, z]))
    n = np.array([-0.02, 0.0, 1.0]) / np.linalg.norm([-0.02, 0.0, 1.0])
    assert (a, b, c) == pytest.approx(tuple(n), abs=1e-9)
    assert d == pytest.approx(-0.7 * n[2], abs=1e-9)


@pytest.mark.parametrize("kind,code", [
    (FailureKind.PLANNING, Code.IK_FAILED), (FailureKind.PLANNING, Code.PLAN_FAILED),
    (FailureKind.PLANNING, Code.COLLISION), (FailureKind.EXECUTION, Code.COLLISION),
    (FailureKind.PLANNING, Code.CARTESIAN_INCOMPLETE),
])
def test_motion_codes_round_trip(kind, code):
    success = convert.motion_success(Failure(kind, code, "x"))
    assert success < 0
    f = convert.motion_failure(success, "move_to_pose")
    assert (f.kind, f.code) == (kind, code)


def test_fridas_zero_is_plan_failed_and_positive_is_success():
    assert convert.motion_failure(1, "m") is None and convert.motion_failure(7, "m") is None
    assert convert.motion_failure(0, "m").code == Code.PLAN_FAILED
    assert convert.motion_success(None) == 1


def test_failure_message_round_trip_and_plain_message():
    f = Failure(FailureKind.PERCEPTION, Code.NOT_ELONGATED, "eigen ratio 1.2 < 2.0")
    back = convert.failure_from_message(convert.failure_message(f), FailureKind.PERCEPTION,
                                        Code.OBJECT_NOT_FOUND, "flat_grasp")
    assert (back.code, back.message) == (Code.NOT_ELONGATED, "eigen ratio 1.2 < 2.0")
    plain = convert.failure_from_message("object not found", FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND, "fg")
    assert plain.code == Code.OBJECT_NOT_FOUND and "object not found" in plain.message


def test_descent_json_round_trip_and_bad_answer():
    r = DescentResult(0.083, True, 0.761)
    assert convert.descent_from_json(convert.descent_to_json(r)) == r
    with pytest.raises(BackendError, match="bad guarded descent"):
        convert.descent_from_json("{}")


# --------------------------------------------------------------------------- the client's Cluster


def _bottle_on_table() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(2)
    a = rng.uniform(-np.pi / 2, np.pi / 2, 600)  # the camera sees the front half of the wall
    h = rng.uniform(0.0, 0.2, 600)
    bottle = np.column_stack([0.5 + 0.033 * np.cos(a), 0.1 + 0.033 * np.sin(a), 0.72 + 0.01 + h])
    g = np.mgrid[0.1:0.9:0.01, -0.4:0.6:0.01].reshape(2, -1).T
    table = np.column_stack([g, np.full(len(g), 0.72)])
    return bottle, table


def test_cluster_from_fridas_answers_builds_the_sims_primitives():
    from frida_bt.backends.ros2.perception import RosPerception

    bottle, table = _bottle_on_table()
    cluster = RosPerception(caller=None)._cluster("bottle", bottle, Point((0.5, 0.1, 0.8)), table, [])
    assert [p.id for p in cluster.primitives] == ["table", "bottle"]
    assert cluster.plane == pytest.approx((0.0, 0.0, 1.0, -0.72), abs=1e-9)
    box = cluster.primitives[0]
    assert box.pose.position[2] + box.dimensions[2] / 2 == pytest.approx(0.72)  # top face on the plane
    assert box.dimensions[0] == pytest.approx(0.79, abs=1e-6)  # the table inside the +-0.5 m crop
    assert cluster.primitives[1].shape == "cylinder"
    assert cluster.primitives[1].dimensions[0] == pytest.approx(0.033 + 0.005, abs=0.003)  # radius + padding
    assert len(cluster.scene_points) > 0 and cluster.height == pytest.approx(0.2, abs=0.005)


def test_cluster_prefers_the_servers_primitives():
    from frida_bt.backends.ros2.perception import RosPerception

    bottle, table = _bottle_on_table()
    served = [CollisionObject("other_0", "box", Pose((0.6, 0.3, 0.8)), (0.05, 0.05, 0.1)),
              CollisionObject("bottle", "cylinder", Pose((0.5, 0.1, 0.83)), (0.035, 0.21)),
              CollisionObject("table", "box", Pose((0.5, 0.1, 0.71)), (0.8, 1.0, 0.025)),
              CollisionObject("shelf_ceiling_guard", "box", Pose((0.5, 0.1, 1.2)), (0.4, 0.8, 0.2))]
    cluster = RosPerception(caller=None)._cluster("bottle", bottle, Point((0.5, 0.1, 0.8)), table, served)
    assert [p.id for p in cluster.primitives] == ["table", "bottle", "other_0"]
    assert cluster.primitives[1] is served[1]
