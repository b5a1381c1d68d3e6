"""serve manipulation's goal -> tree mapping and the pick result it keeps (no ROS needed)."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt.serve.tasks import PICK, PICK_CLOSEST, PLACE, POUR, Goal, TaskPlanner, UnsupportedGoal, place_side
from frida_bt.types import Code, PickResult, Pose

TREES = Path(__file__).resolve().parents[2] / "trees"
HELD = PickResult("bottle", Pose((0.1, -0.5, 0.2)), 0.9, 0.08, 0.2)


def test_pick_runs_manipulation_and_keeps_its_result_for_the_next_place() -> None:
    planner = TaskPlanner(TREES)
    pick = planner.call_for(Goal(PICK, object_name="bottle"))
    assert pick.tree == TREES / "manipulation.yaml"
    assert pick.params == {"task_type": "pick", "object": "bottle", "then_place": True}
    assert pick.inputs == {}
    planner.finished(Goal(PICK, object_name="bottle"), True, {"pick_result": HELD})
    place = planner.call_for(Goal(PLACE))
    assert place.tree == TREES / "place.yaml"
    assert place.inputs == {"pick_result": HELD}
    assert place.params == {"prefer_closest": True, "close_to": "", "side": "", "look_here": True}


def test_a_failed_pick_forgets_the_result_and_a_lone_place_assumes_a_hold() -> None:
    planner = TaskPlanner(TREES)
    planner.finished(Goal(PICK, object_name="bottle"), True, {"pick_result": HELD})
    planner.finished(Goal(PICK, object_name="can"), False, {})
    place = planner.call_for(Goal(PLACE))
    assert place.tree == TREES / "manipulation.yaml" and place.params["task_type"] == "place"
    assert place.inputs == {}


def test_only_a_successful_place_empties_the_hand() -> None:
    planner = TaskPlanner(TREES)
    planner.finished(Goal(PICK, object_name="bottle"), True, {"pick_result": HELD})
    planner.finished(Goal(PLACE), False, {})
    assert planner.held == HELD
    planner.finished(Goal(PLACE), True, {})
    assert planner.held is None


def test_scan_environment_and_skip_initial_pose_reach_the_trees() -> None:
    planner = TaskPlanner(TREES)
    pick = planner.call_for(Goal(PICK, object_name="bottle", scan_environment=True))
    assert pick.params["scan_environment"] is True
    assert "look_here" not in planner.call_for(Goal(PLACE)).params
    lone_place = planner.call_for(Goal(PLACE, skip_initial_pose=True))
    assert lone_place.params["look_here"] is True and lone_place.tree == TREES / "manipulation.yaml"


def test_every_call_the_planner_makes_validates_against_its_tree() -> None:
    from frida_bt.trees import load_tree

    planner = TaskPlanner(TREES)
    goals = [Goal(PICK, object_name="bottle", scan_environment=True), Goal(PLACE, skip_initial_pose=True),
             Goal(POUR, pour_object="cup", bowl_name="bowl")]
    for goal in goals:
        call = planner.call_for(goal)
        load_tree(call.tree, call.params)  # raises on an unknown or mistyped param
    planner.held = HELD
    call = planner.call_for(Goal(PLACE, skip_initial_pose=True, close_to="can", special_request=""))
    load_tree(call.tree, call.params)


def test_pour_passes_its_params() -> None:
    call = TaskPlanner(TREES).call_for(Goal(POUR, pour_object="cup", bowl_name="bowl", object_already_grasped=True))
    assert call.params == {"task_type": "pour", "object": "cup", "object_already_grasped": True, "bowl": "bowl"}


@pytest.mark.parametrize("goal, words", [
    (Goal(PICK_CLOSEST), "PICK_CLOSEST is not supported"),
    (Goal(7), "unknown task_type 7"),
    (Goal(PICK), "PICK needs pick_params.object_name"),
    (Goal(PLACE, is_trash=True), "is_trash is not supported"),
    (Goal(PLACE, forced_pose=True), "forced_pose is not supported"),
])
def test_refused_goals_say_why(goal: Goal, words: str) -> None:
    with pytest.raises(UnsupportedGoal) as err:
        TaskPlanner(TREES).call_for(goal)
    assert words in str(err.value)
    assert err.value.failure.code == Code.MISSING_INPUT and err.value.failure.node == "manipulation_action_server"


@pytest.mark.parametrize("request_, close_to, expected", [
    ('{"request": "close_by", "object": "can", "position": "left"}', "", ("can", "left")),
    ('{"request": "close_by", "object": "can"}', "", ("can", "close")),
    ('{"request": "close_by", "object": "can", "position": "top"}', "", ("can", "close")),
    ("not json", "cup", ("cup", "")),
    ("", "cup", ("cup", "")),
    ('{"request": "other"}', "cup", ("cup", "")),
])
def test_special_request_close_by(request_: str, close_to: str, expected: tuple[str, str]) -> None:
    assert place_side(request_, close_to) == expected


def test_the_call_describes_itself_for_the_log() -> None:
    planner = TaskPlanner(TREES)
    planner.held = HELD
    assert planner.call_for(Goal(PLACE, close_to="can")).describe() == \
        "place.yaml prefer_closest=True close_to=can side= look_here=True inputs=pick_result"


def test_feedback_is_the_running_path_and_the_failure_line() -> None:
    from py_trees.common import Status

    from frida_bt.serve.manipulation import failure_feedback, running_path
    from frida_bt.types import Failure, FailureKind

    class Node:
        def __init__(self, name: str, status: Status, children: tuple = ()) -> None:
            self.name, self.status, self.children = name, status, children

    leaf = Node("pre_grasp", Status.RUNNING)
    root = Node("pick", Status.RUNNING, (Node("detect", Status.SUCCESS), Node("attempt", Status.RUNNING, (leaf,))))
    assert running_path(root) == "pick/attempt/pre_grasp"
    assert running_path(Node("pick", Status.SUCCESS)) == ""
    failure = Failure(FailureKind.PLANNING, "IK_FAILED", "no IK", "pick/attempt/pre_grasp")
    assert failure_feedback(failure) == "FAILURE IK_FAILED at pick/attempt/pre_grasp: no IK"


def test_a_wire_goal_reads_into_the_fields_the_planner_uses() -> None:
    action = pytest.importorskip("frida_interfaces.action")
    from frida_bt.serve.manipulation import goal_from_msg

    msg = action.ManipulationAction.Goal(task_type=PLACE, scan_environment=True)
    msg.place_params.skip_initial_pose = True
    msg.place_params.forced_pose.header.frame_id = "base_link"  # a frame alone is not a forced pose
    goal = goal_from_msg(msg)
    assert (goal.task_type, goal.scan_environment, goal.skip_initial_pose, goal.forced_pose) == (PLACE, True, True, False)
    msg.place_params.forced_pose.pose.position.x = 0.4
    msg.place_params.is_trash = True
    goal = goal_from_msg(msg)
    assert goal.forced_pose and goal.is_trash
