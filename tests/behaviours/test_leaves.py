"""Every leaf on the fakes: success writes its output, failures are recorded with kind and code,
preemption cancels the Job exactly once, and a raising backend never escapes tick()."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from frida_bt.constants import HAND_BOX, NAMED_POSES, SAFETY_HEIGHT
from frida_bt.types import Code, Failure, FailureKind, Grasp, PickResult, Point, Pose

# leaf, params, input keys, backend, call, output key
ACTIONS = [
    ("detect", {"label": "bottle"}, [], "perception", "detect", "target"),
    ("cluster_object", {}, ["target"], "perception", "pick_cloud", "cluster"),
    ("place_perception", {}, [], "perception", "place_cloud", "plane"),
    ("flat_grasp", {"label": "fork"}, [], "perception", "flat_grasp", "flat_pose"),
    ("rim_grasp", {"label": "bowl"}, [], "perception", "rim_grasp", "flat_pose"),
    ("generate_grasps", {"config": "top"}, ["cluster"], "grasping", "grasps", "grasps"),
    ("heatmap_place", {}, ["plane"], "placing", "place_points", "place_points"),
    ("snap_to_plane", {}, ["place_point", "plane"], "placing", "snap_to_plane", "place_point"),
    ("move_joints", {"pose": "table_stare"}, [], "motion", "move_joints", None),
    ("approach", {}, ["grasp"], "motion", "move_to_pose", "ee_target"),
    ("move_to_grasp", {}, ["grasp"], "motion", "move_to_pose", "ee_target"),
    ("move_above", {}, ["flat_pose"], "motion", "move_to_pose", "ee_target"),
    ("lift", {}, ["ee_target"], "motion", "move_to_pose", "ee_target"),
    ("move_to_place", {"above": 0.1}, ["place_point", "pick_result"], "motion", "move_to_pose", "ee_target"),
    ("go_to_hand", {}, ["hand_point"], "motion", "move_to_pose", "ee_target"),
    ("move_above_bowl", {}, ["pour_plan"], "motion", "move_to_pose", "ee_target"),
    ("pour", {"hold": 0.1}, ["pour_plan"], "motion", "move_to_pose", None),
    ("open_gripper", {}, [], "gripper", "open", None),
    ("close_gripper", {}, [], "gripper", "close", None),
    ("add_collision_objects", {}, ["cluster"], "motion", "add_objects", None),
    ("remove_collision_objects", {"ids": ("table",)}, [], "motion", "remove_objects", None),
    ("clear_scene", {}, [], "motion", "remove_objects", None),
    ("clear_octomap", {}, [], "motion", "clear_octomap", None),
    ("scan_environment", {}, [], "motion", "update_octomap", None),
    ("detach_object", {}, ["target"], "motion", "detach", None),
    ("object_on_table", {}, ["plane", "pick_result"], "perception", "detect", None),
]
IDS = [a[0] for a in ACTIONS]
WORLD_PREP = {"detach_object": lambda world: world.attached.add("bottle")}
"""World state a leaf's success needs beyond its inputs."""


def _prepare(kit, values, inputs):
    for key in inputs:
        kit.put(key, values[key])


@pytest.mark.parametrize("name, params, inputs, backend, call, output", ACTIONS, ids=IDS)
def test_action_succeeds_and_writes_its_output(kit, values, name, params, inputs, backend, call, output) -> None:
    _prepare(kit, values, inputs)
    kw = kit.fakes()
    WORLD_PREP.get(name, lambda world: None)(kw["motion"].world)
    node = kit.leaf(name, **params)
    status, _ = kit.tick(node, kw)
    assert status is Status.SUCCESS, node.feedback_message
    assert call in kw["motion"].world.calls
    if output is not None:
        assert kit.has(output)
    assert not kit.has("last_failure")


@pytest.mark.parametrize("name, params, inputs, backend, call, output", ACTIONS, ids=IDS)
def test_preempting_a_running_action_cancels_its_job_once(kit, values, name, params, inputs, backend, call,
                                                          output) -> None:
    _prepare(kit, values, inputs)
    kw = dict(kit.fakes(f"{call}=hang"))
    spy = kit.CancelCounter(kw[backend])
    kw[backend] = spy
    node = kit.leaf(name, **params)
    status, ticks = kit.tick(node, kw, max_ticks=3)
    assert status is Status.RUNNING and ticks == 3
    node.stop(Status.INVALID)
    node.stop(Status.INVALID)  # a second terminate is harmless
    node.terminate(Status.INVALID)
    assert spy.jobs and sum(j.cancels for j in spy.jobs) == 1


@pytest.mark.parametrize("name, params, inputs, backend, call, output", ACTIONS, ids=IDS)
def test_a_raising_backend_fails_the_leaf_not_the_tree(kit, values, name, params, inputs, backend, call,
                                                       output) -> None:
    _prepare(kit, values, inputs)
    node = kit.leaf(name, **params)
    status, ticks = kit.tick(node, kit.fakes(f"{call}=raise"))
    assert (status, ticks) == (Status.FAILURE, 1)
    failure = kit.get("last_failure")
    assert (failure.kind, failure.code) == (FailureKind.EXECUTION, Code.BACKEND_ERROR)
    assert "scripted exception" in failure.message and failure.node == name


FAILURES = [
    ("detect", {"label": "bottle"}, [], "detect=miss", FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND),
    ("detect", {"label": "banana"}, [], None, FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND),
    ("detect", {"label": "bottle"}, [], "detect=far", FailureKind.PERCEPTION, Code.OUT_OF_REACH),
    ("cluster_object", {}, [], None, FailureKind.PRECONDITION, Code.MISSING_INPUT),
    ("cluster_object", {}, ["target"], "pick_cloud=miss", FailureKind.PERCEPTION, Code.NO_CLUSTER),
    ("place_perception", {}, [], "place_cloud=miss", FailureKind.PERCEPTION, Code.NO_PLANE),
    ("flat_grasp", {"label": "bottle"}, [], None, FailureKind.PERCEPTION, Code.NOT_ELONGATED),
    ("generate_grasps", {}, ["cluster"], "grasps=miss", FailureKind.PLANNING, Code.NO_GRASP),
    ("heatmap_place", {}, ["plane"], "place_points=miss", FailureKind.PLANNING, Code.NO_PLACE_POINT),
    ("heatmap_place", {"close_to": "can"}, ["plane"], None, FailureKind.PRECONDITION, Code.MISSING_INPUT),
    ("move_joints", {"pose": "nav_pose"}, [], "move_joints=fail:PLAN_FAILED", FailureKind.PLANNING,
     Code.PLAN_FAILED),
    ("approach", {}, ["grasp"], "move_to_pose=fail:IK_FAILED", FailureKind.PLANNING, Code.IK_FAILED),
    ("move_to_grasp", {}, ["grasp"], "move_to_pose=fail:COLLISION", FailureKind.PLANNING, Code.COLLISION),
    ("lift", {}, [], None, FailureKind.PRECONDITION, Code.MISSING_INPUT),
    ("guarded_descent", {}, ["ee_target"], "guarded_descent=miss", FailureKind.EXECUTION, Code.NO_CONTACT),
    ("close_gripper", {}, [], "close=fail:GRASP_FAILED", FailureKind.EXECUTION, Code.GRASP_FAILED),
    ("attach_object", {"object_id": "ghost"}, [], None, FailureKind.EXECUTION, Code.BACKEND_ERROR),
    ("detach_object", {}, ["target"], None, FailureKind.PRECONDITION, Code.BACKEND_ERROR),
    ("object_in_gripper", {}, [], None, FailureKind.POSTCONDITION, Code.GRASP_FAILED),
    ("object_on_table", {"label": "ghost"}, ["plane", "pick_result"], None, FailureKind.PERCEPTION,
     Code.OBJECT_NOT_FOUND),
]


@pytest.mark.parametrize("name, params, inputs, script, kind, code", FAILURES,
                         ids=[f"{f[0]}-{f[5]}" for f in FAILURES])
def test_failure_is_recorded_with_kind_and_code(kit, values, name, params, inputs, script, kind, code) -> None:
    _prepare(kit, values, inputs)
    node = kit.leaf(name, **params)
    status, _ = kit.tick(node, kit.fakes(script))
    assert status is Status.FAILURE
    failure = kit.get("last_failure")
    assert isinstance(failure, Failure)
    assert (failure.kind, failure.code, failure.node) == (kind, code, name)
    assert node.failure == failure


def test_latency_keeps_the_leaf_running_on_the_sim_clock(kit) -> None:
    node = kit.leaf("close_gripper")
    status, ticks = kit.tick(node, kit.fakes("close=ok~0.5"))
    # 0.5 s at 0.02 s per tick: done on the tick at t = 0.50 s, the 26th.
    assert (status, ticks) == (Status.SUCCESS, 26)


def test_detect_writes_the_target_point(kit) -> None:
    kit.tick(kit.leaf("detect", label="can"), kit.fakes())
    assert kit.get("target").point.xyz == (0.15, -0.40, 0.06)


def test_approach_backs_off_along_the_approach_axis_and_allows_the_target(kit, values) -> None:
    grasp = values["grasp"]
    kit.put("grasp", grasp)
    kit.put("target", values["target"])
    kw = kit.fakes()
    node = kit.leaf("approach", offset=0.1)
    assert kit.tick(node, kw)[0] is Status.SUCCESS
    pre = kit.get("ee_target")
    assert pre.position[2] == pytest.approx(grasp.pose.position[2] + 0.1)  # top-down: back off = up
    assert pre.orientation == grasp.pose.orientation
    assert node.allowed() == ("bottle",)


def test_lift_raises_the_last_commanded_pose(kit, values) -> None:
    start = values["ee_target"]
    kit.put("ee_target", start)
    assert kit.tick(kit.leaf("lift"), kit.fakes())[0] is Status.SUCCESS
    assert kit.get("ee_target").position[2] == pytest.approx(start.position[2] + SAFETY_HEIGHT)


def test_guarded_descent_stops_on_the_surface_and_updates_the_pose(kit) -> None:
    kw = kit.fakes()
    above = Pose((0.0, -0.45, 0.35), (0.0, 1.0, 0.0, 0.0))
    kit.put("ee_target", above)
    kw["motion"].world.move_tcp(above)
    assert kit.tick(kit.leaf("guarded_descent", max_distance=0.2), kw)[0] is Status.SUCCESS
    descent = kit.get("descent")
    assert descent.contact and descent.descended == pytest.approx(0.15)  # the bottle's top is at 0.20 m
    assert kit.get("ee_target").position[2] == pytest.approx(0.20)


def test_a_set_down_stops_just_below_where_the_held_object_should_touch(kit) -> None:
    kw = kit.fakes()
    above = Pose((0.0, -0.45, 0.35), (0.0, 1.0, 0.0, 0.0))
    kit.put("ee_target", above)
    kw["motion"].world.move_tcp(above)
    kit.put("place_point", Point((0.0, -0.45, 0.0), "link_base"))
    kit.put("pick_result", PickResult("can", above, 0.9, 0.30, 0.12))  # expected to touch 5 cm down
    node = kit.leaf("guarded_descent", max_distance=0.2, require_contact=False, beyond_expected=0.01)
    assert node.distance() == pytest.approx(0.06)
    assert kit.tick(node, kw)[0] is Status.SUCCESS
    assert kit.get("descent").descended == pytest.approx(0.06)  # not on to the bottle top 15 cm down
    kit.put("pick_result", PickResult("can", above, 0.9, 0.40, 0.12))  # held lower than it could be
    assert node.distance() == pytest.approx(0.01)


def test_heatmap_place_sends_the_hand_as_held_where_it_sets_the_object_down(kit) -> None:
    node = kit.leaf("heatmap_place")
    assert node.hand_points() == ()  # nothing held: the object's footprint alone
    down = (0.0, 1.0, 0.0, 0.0)  # top-down: the approach axis (+z of the grasp frame) points down
    kit.put("pick_result", PickResult("can", Pose((0.0, -0.5, 0.3), down), 0.9, 0.095, 0.122))
    hand = np.array(node.hand_points())
    (x0, x1), (y0, y1), (z0, z1) = HAND_BOX
    assert hand[:, 2].min() == pytest.approx(0.095 - z1) and hand[:, 2].max() == pytest.approx(0.095 - z0)
    assert hand[:, 1].min() == pytest.approx(-y1) and hand[:, 0].max() == pytest.approx(x1)
    assert np.diff(np.unique(hand[:, 2].round(6))).max() <= 0.02 + 1e-9  # no gap wider than the spacing


def test_move_to_place_holds_the_pick_orientation_at_the_pick_height(kit, values) -> None:
    kit.put("place_point", values["place_point"])
    held = PickResult("bottle", Pose((0, 0, 0), (0.0, 1.0, 0.0, 0.0)), 0.9, 0.18, 0.2)
    kit.put("pick_result", held)
    assert kit.tick(kit.leaf("move_to_place", above=0.05, clearance=0.01), kit.fakes())[0] is Status.SUCCESS
    pose = kit.get("ee_target")
    assert pose.position[2] == pytest.approx(values["place_point"].xyz[2] + 0.18 + 0.01 + 0.05)
    assert pose.orientation == held.pick_pose.orientation


def test_make_pick_result_measures_the_grasp_above_the_lowest_point(kit, values) -> None:
    for key in ("target", "grasp", "cluster"):
        kit.put(key, values[key])
    assert kit.tick(kit.leaf("make_pick_result"), kit.fakes())[0] is Status.SUCCESS
    result = kit.get("pick_result")
    lowest = float(values["cluster"].points[:, 2].min())
    assert result.object_pick_height == pytest.approx(values["grasp"].pose.position[2] - lowest)
    assert result.object_pick_height > 0 and result.grasp_score == values["grasp"].score
    assert result.object_height == pytest.approx(values["cluster"].height)


def test_make_pick_result_is_never_zero(kit, values) -> None:
    g = values["grasp"]
    low = float(values["cluster"].points[:, 2].min())
    kit.put("grasp", Grasp(Pose((0.0, -0.45, low - 0.01), g.pose.orientation), g.width, g.score, g.approach))
    kit.put("target", values["target"])
    kit.put("cluster", values["cluster"])
    kit.tick(kit.leaf("make_pick_result"), kit.fakes())
    assert kit.get("pick_result").object_pick_height > 0


def test_move_joints_reaches_the_named_pose(kit) -> None:
    kw = kit.fakes()
    kit.tick(kit.leaf("move_joints", pose="cutlery_stare"), kw)
    assert kw["motion"].joints() == NAMED_POSES["cutlery_stare"]


def test_pour_tilts_about_the_lip_holds_and_rights_again(kit, values) -> None:
    from frida_bt.behaviours import geometry as geo

    plan = values["pour_plan"]
    kit.put("pour_plan", plan)
    kw = kit.fakes()
    poses = []
    real = kw["motion"].move_to_pose
    kw["motion"].move_to_pose = lambda pose, options: poses.append((pose, options.planner_id)) or real(pose, options)
    status, ticks = kit.tick(kit.leaf("pour", hold=1.0, tilt=120.0, steps=3), kw)  # degrees
    assert status is Status.SUCCESS and ticks >= 51  # the 1.0 s hold at 0.02 s per tick
    assert [planner for _, planner in poses] == ["cartesian"] * 6
    up = geo.rotate(plan.upright.orientation, (0.0, 0.0, 1.0))
    for (pose, _), k in zip(poses, (1, 2, 3, 2, 1, 0)):
        # each segment end is the upright pose turned by k/3 of the tilt about the lip: the lip stays put
        turn = math.acos(max(-1.0, min(1.0, geo.dot(up, geo.rotate(pose.orientation, (0.0, 0.0, 1.0))))))
        assert turn == pytest.approx(math.radians(40.0) * k, abs=1e-9)
        lever = math.dist(pose.position, plan.lip)
        assert lever == pytest.approx(math.dist(plan.upright.position, plan.lip), abs=1e-9)
    assert poses[-1][0] == plan.upright


def test_wait_uses_the_injected_clock(kit) -> None:
    status, ticks = kit.tick(kit.leaf("wait", seconds=0.2), kit.fakes())
    assert (status, ticks) == (Status.SUCCESS, 11)


def test_set_point_and_held_pick_result(kit, values) -> None:
    kw = kit.fakes()
    kit.tick(kit.leaf("set_point", xyz=(0.1, -0.4, 0.3)), kw)
    assert kit.get("hand_point").xyz == (0.1, -0.4, 0.3)
    kit.tick(kit.leaf("held_pick_result", label="cup"), kw)
    assumed = kit.get("pick_result")
    assert (assumed.object_name, assumed.object_pick_height) == ("cup", 0.10)
    kit.put("pick_result", values["pick_result"])
    kit.tick(kit.leaf("held_pick_result", "again", label="cup"), kw)
    assert kit.get("pick_result") == values["pick_result"]  # the caller's result passes through


def test_a_retreat_may_touch_the_released_object(kit, values) -> None:
    kit.put("ee_target", values["ee_target"])
    kit.put("pick_result", values["pick_result"])
    kw = kit.fakes()
    seen = []
    real = kw["motion"].move_to_pose
    kw["motion"].move_to_pose = lambda pose, options: seen.append(options.allowed_contacts) or real(pose, options)
    kit.tick(kit.leaf("lift", "plain"), kw)
    kit.tick(kit.leaf("lift", "retreat", allow_held=True, allow=("table",)), kw)
    assert seen == [(), ("bottle", "table")]
