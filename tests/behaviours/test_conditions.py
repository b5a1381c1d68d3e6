"""Conditions: postconditions ask the backends; branch choices never overwrite last_failure."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from frida_bt.types import Code, Failure, FailureKind, Pose


def _pick_sequence(kit, *extra):
    return py_trees.composites.Sequence("pick", memory=True, children=[
        kit.leaf("detect", label="bottle"), kit.leaf("cluster_object"), kit.leaf("add_collision_objects"),
        kit.leaf("generate_grasps"), kit.leaf("approach"), kit.leaf("move_to_grasp"), kit.leaf("close_gripper"),
        kit.leaf("object_in_gripper"), *extra,
    ])


def _first_grasp(kit, kw):
    kit.tick(py_trees.composites.Sequence("prep", memory=True, children=[
        kit.leaf("detect", label="bottle"), kit.leaf("cluster_object"), kit.leaf("generate_grasps")]), kw)
    kit.put("grasp", kit.get("grasps")[0])


def test_closing_after_a_successful_approach_holds_the_object(kit) -> None:
    kw = kit.fakes()
    _first_grasp(kit, kw)
    root = _pick_sequence(kit, kit.leaf("attach_object"), kit.leaf("lift"),
                          kit.leaf("object_in_gripper", "still_holding", code=Code.GRASP_SLIPPED))
    assert kit.tick(root, kw)[0] is Status.SUCCESS
    world = kw["motion"].world
    assert world.held == "bottle" and "bottle" in world.attached
    assert kw["gripper"].state().contact and kw["gripper"].state().width == 0.065


def test_a_slipping_close_reports_no_contact(kit) -> None:
    kw = kit.fakes("close=slip")
    _first_grasp(kit, kw)
    root = _pick_sequence(kit)
    assert kit.tick(root, kw)[0] is Status.FAILURE
    failure = kit.get("last_failure")
    assert (failure.kind, failure.code, failure.node) == (FailureKind.POSTCONDITION, Code.GRASP_FAILED,
                                                          "pick/object_in_gripper")
    assert "no contact" in failure.message


def test_a_slip_during_the_lift_is_grasp_slipped(kit) -> None:
    kw = kit.fakes("state=ok,slip")
    _first_grasp(kit, kw)
    root = _pick_sequence(kit, kit.leaf("lift"), kit.leaf("object_in_gripper", "still_holding",
                                                          code=Code.GRASP_SLIPPED))
    assert kit.tick(root, kw)[0] is Status.FAILURE
    assert kit.get("last_failure").code == Code.GRASP_SLIPPED
    assert kw["motion"].world.held is None


def test_closing_on_nothing_is_grasp_failed(kit) -> None:
    kw = kit.fakes()
    node = py_trees.composites.Sequence("s", memory=True, children=[
        kit.leaf("close_gripper"), kit.leaf("object_in_gripper")])
    assert kit.tick(node, kw)[0] is Status.FAILURE
    assert kit.get("last_failure").code == Code.GRASP_FAILED


def test_is_one_of_chooses_without_recording(kit) -> None:
    kw = kit.fakes()
    yes = kit.leaf("is_one_of", "yes", value="fork", options=("fork", "knife"))
    no = kit.leaf("is_one_of", "no", value="bottle", options=("fork", "knife"))
    assert kit.tick(yes, kw)[0] is Status.SUCCESS
    assert kit.tick(no, kw)[0] is Status.FAILURE
    assert not kit.has("last_failure") and no.failure is None
    assert "not in" in no.feedback_message


def test_failure_is_matches_the_last_failure_code(kit) -> None:
    kw = kit.fakes()
    kit.put("last_failure", Failure(FailureKind.POSTCONDITION, Code.GRASP_SLIPPED, "slipped", "pick/x"))
    match = kit.leaf("failure_is", "match", codes=(Code.GRASP_SLIPPED, Code.NO_CONTACT))
    other = kit.leaf("failure_is", "other", codes=(Code.PLAN_FAILED,))
    assert kit.tick(match, kw)[0] is Status.SUCCESS
    assert kit.tick(other, kw)[0] is Status.FAILURE
    assert kit.get("last_failure").code == Code.GRASP_SLIPPED  # untouched by the failed choice


def test_failure_is_without_a_failure_is_false(kit) -> None:
    assert kit.tick(kit.leaf("failure_is", codes=(Code.PLAN_FAILED,)), kit.fakes())[0] is Status.FAILURE
    assert not kit.has("last_failure")


def test_recovery_by_code_in_a_selector(kit) -> None:
    kw = kit.fakes("move_to_pose=fail:PLAN_FAILED")
    kit.put("ee_target", Pose((0.0, -0.45, 0.3), (0.0, 1.0, 0.0, 0.0)))
    root = py_trees.composites.Selector("recover", memory=True, children=[
        kit.leaf("lift"),
        py_trees.composites.Sequence("replan", memory=True, children=[
            kit.leaf("failure_is", codes=(Code.PLAN_FAILED,)), kit.leaf("move_joints", pose="nav_pose")]),
    ])
    assert kit.tick(root, kw)[0] is Status.SUCCESS
    assert kw["motion"].world.calls == ["move_to_pose", "move_joints"]


def test_is_tall_and_is_true(kit, values) -> None:
    kw = kit.fakes()
    kit.put("cluster", values["cluster"])  # the 20 cm bottle
    assert kit.tick(kit.leaf("is_tall", min_height=0.06), kw)[0] is Status.SUCCESS
    assert kit.tick(kit.leaf("is_tall", "taller", min_height=0.30), kw)[0] is Status.FAILURE
    assert kit.tick(kit.leaf("is_true", value=True), kw)[0] is Status.SUCCESS
    assert kit.tick(kit.leaf("is_true", "false", value=False), kw)[0] is Status.FAILURE
    assert not kit.has("last_failure")


def test_is_low_holds_up_to_its_height_and_records_no_failure(kit, values) -> None:
    kw = kit.fakes()
    kit.put("cluster", values["cluster"])  # the 20 cm bottle
    assert kit.tick(kit.leaf("is_low", max_height=0.04), kw)[0] is Status.FAILURE
    assert kit.tick(kit.leaf("is_low", "under_a_shelf", max_height=0.30), kw)[0] is Status.SUCCESS
    assert not kit.has("last_failure")


def test_object_on_table_after_a_place(kit, values) -> None:
    kw = kit.fakes()
    kit.put("plane", values["plane"])
    kit.put("pick_result", values["pick_result"])
    kit.put("place_point", values["place_point"])
    # the bottle still stands where it was: far from the place point
    assert kit.tick(kit.leaf("object_on_table"), kw)[0] is Status.FAILURE
    assert kit.get("last_failure").code == Code.NOT_PLACED
    kit.put("place_point", type(values["place_point"])((0.0, -0.45, 0.0)))
    assert kit.tick(kit.leaf("object_on_table", "again"), kw)[0] is Status.SUCCESS


def test_object_upright_tells_a_standing_object_from_one_that_fell_over(kit, values) -> None:
    from dataclasses import replace

    kw = kit.fakes()
    kit.put("plane", values["plane"])
    kit.put("pick_result", values["pick_result"])  # the bottle, picked 0.20 m tall
    kit.put("place_point", type(values["place_point"])((0.0, -0.45, 0.0)))
    assert kit.tick(kit.leaf("object_on_table"), kw)[0] is Status.SUCCESS
    assert kit.get("placed").label == "bottle"
    assert kit.tick(kit.leaf("object_upright"), kw)[0] is Status.SUCCESS
    world = kw["motion"].world
    world.objects["bottle"] = replace(world.objects["bottle"], size=(0.20, 0.065, 0.065))  # on its side
    assert kit.tick(kit.leaf("object_upright", "again"), kw)[0] is Status.FAILURE
    failure = kit.get("last_failure")
    assert failure.code == Code.NOT_PLACED and "fell over" in failure.message


def test_an_opening_that_fits_no_object_is_not_a_grasp(kit, values) -> None:
    from frida_bt.types import GripperState

    class Stalled:  # fingers stopped on the table: contact, but nearly open (measured in the sim)
        def state(self):
            return GripperState(0.0868, True, False)

    kw = dict(kit.fakes())
    kw["gripper"] = Stalled()
    assert kit.tick(kit.leaf("object_in_gripper"), kw)[0] is Status.FAILURE
    assert "outside" in kit.get("last_failure").message


def test_the_opening_must_match_the_grasp_width(kit, values) -> None:
    from frida_bt.types import GripperState

    class Narrow:
        def state(self):
            return GripperState(0.02, True, True)

    kw = dict(kit.fakes())
    kw["gripper"] = Narrow()
    kit.put("grasp", values["grasp"])  # expects the bottle's 65 mm
    assert kit.tick(kit.leaf("object_in_gripper"), kw)[0] is Status.FAILURE
    assert "expected 65" in kit.get("last_failure").message
    assert kit.tick(kit.leaf("object_in_gripper", "loose", width_tolerance=0.05), kw)[0] is Status.SUCCESS


def test_failure_is_can_match_the_failing_node(kit) -> None:
    kw = kit.fakes()
    kit.put("last_failure", Failure(FailureKind.PLANNING, Code.IK_FAILED, "no IK", "pick/attempt/grasp/pre_grasp"))
    assert kit.tick(kit.leaf("failure_is", "at_pre", at=("pre_grasp",)), kw)[0] is Status.SUCCESS
    assert kit.tick(kit.leaf("failure_is", "at_lift", at=("lift",)), kw)[0] is Status.FAILURE
    assert kit.tick(kit.leaf("failure_is", "both", codes=(Code.IK_FAILED,), at=("pre_grasp",)), kw)[0] is Status.SUCCESS
    assert kit.tick(kit.leaf("failure_is", "code", codes=(Code.COLLISION,), at=("pre_grasp",)), kw)[0] is Status.FAILURE


def test_scene_undisturbed_fails_after_a_collision_or_a_lost_object(kit) -> None:
    kw = kit.fakes()
    assert kit.tick(kit.leaf("scene_undisturbed", "nothing_failed"), kw)[0] is Status.SUCCESS
    kit.put("last_failure", Failure(FailureKind.POSTCONDITION, Code.GRASP_FAILED, "no contact", "pick/a/holding"))
    assert kit.tick(kit.leaf("scene_undisturbed", "closed_on_air"), kw)[0] is Status.SUCCESS
    for code, node in ((Code.COLLISION, "pre_grasp"), (Code.GRASP_SLIPPED, "still_holding")):
        kit.put("last_failure", Failure(FailureKind.EXECUTION, code, "arm blocked", f"pick/a/{node}"))
        assert kit.tick(kit.leaf("scene_undisturbed", f"after_{node}"), kw)[0] is Status.FAILURE
        last = kit.get("last_failure")
        assert last.code == "OBJECT_DISTURBED" and last.node.endswith(f"after_{node}")
        assert f"with {code} at {node}" in last.message


def test_object_unmoved_tells_an_object_in_place_from_one_that_moved_or_fell(kit) -> None:
    from dataclasses import replace

    kw = kit.fakes()
    assert kit.tick(kit.leaf("detect", label="bottle"), kw)[0] is Status.SUCCESS
    world = kw["motion"].world
    x, y, z = world.objects["bottle"].centroid
    world.objects["bottle"] = replace(world.objects["bottle"], centroid=(x + 0.014, y, z))  # nudged 14 mm
    assert kit.tick(kit.leaf("object_unmoved", "nudged"), kw)[0] is Status.SUCCESS
    world.objects["bottle"] = replace(world.objects["bottle"], centroid=(x, y + 0.01, z - 0.06))  # lying down
    assert kit.tick(kit.leaf("object_unmoved", "fell"), kw)[0] is Status.FAILURE
    last = kit.get("last_failure")
    assert last.code == "OBJECT_DISTURBED" and last.node.endswith("fell")
    assert "61 mm from where it was detected" in last.message
    assert kit.tick(kit.leaf("object_unmoved", "strict", max_shift=0.005), kw)[0] is Status.FAILURE
    del world.objects["bottle"]  # knocked off the table: not seen at all
    assert kit.tick(kit.leaf("object_unmoved", "gone"), kw)[0] is Status.FAILURE
    assert kit.get("last_failure").code == Code.OBJECT_NOT_FOUND  # grasp_attempt.yaml turns it into disturbed


# --------------------------------------------------------------------------- state conditions


def test_is_attached_answers_from_the_planning_scene_and_records_nothing(kit) -> None:
    kw = kit.fakes()
    _first_grasp(kit, kw)
    before = kit.leaf("is_attached")
    assert kit.tick(before, kw)[0] is Status.FAILURE
    assert not kit.has("last_failure") and "'bottle' is not attached (attached: none)" in before.feedback_message
    kit.tick(_pick_sequence(kit, kit.leaf("attach_object")), kw)
    assert kw["motion"].attached() == ("bottle",)
    assert kit.tick(kit.leaf("is_attached"), kw)[0] is Status.SUCCESS  # the target's label
    assert kit.tick(kit.leaf("is_attached", object_id="can"), kw)[0] is Status.FAILURE
    kit.tick(kit.leaf("detach_object"), kw)
    assert kit.tick(kit.leaf("is_attached"), kw)[0] is Status.FAILURE


def test_is_attached_without_a_target_or_pick_result_asks_for_any_object(kit) -> None:
    kw = kit.fakes()
    kw["motion"].world.scene.add("can")
    assert kit.tick(kit.leaf("is_attached"), kw)[0] is Status.FAILURE
    kit.tick(kit.leaf("attach_object", object_id="can"), kw)
    assert kit.tick(kit.leaf("is_attached"), kw)[0] is Status.SUCCESS


def test_is_holding_answers_from_the_gripper_and_records_nothing(kit) -> None:
    kw = kit.fakes()
    _first_grasp(kit, kw)
    assert kit.tick(kit.leaf("is_holding"), kw)[0] is Status.FAILURE and not kit.has("last_failure")
    assert kit.tick(_pick_sequence(kit), kw)[0] is Status.SUCCESS  # closed on the bottle, 65 mm
    assert kit.tick(kit.leaf("is_holding"), kw)[0] is Status.SUCCESS
    assert kit.tick(kit.leaf("is_holding", max_width=0.05), kw)[0] is Status.FAILURE
    kit.tick(kit.leaf("open_gripper"), kw)
    assert kit.tick(kit.leaf("is_holding"), kw)[0] is Status.FAILURE


class _BlindGripper:
    """A gripper like ROS 2 over FRIDA's driver: no gripper entry in /joint_states, no contact sensing."""

    def state(self):  # noqa: ANN201
        from frida_bt.types import GripperState

        return GripperState(0.0, False, True, contact_known=False)


def test_is_holding_says_it_cannot_tell_when_the_gripper_senses_no_contact(kit) -> None:
    kw = {**kit.fakes(), "gripper": _BlindGripper()}
    node = kit.leaf("is_holding")
    assert kit.tick(node, kw)[0] is Status.FAILURE
    failure = kit.get("last_failure")  # recorded: an unknown state is no answer
    assert (failure.kind, failure.code, failure.node) == (FailureKind.PRECONDITION, "STATE_UNKNOWN", "is_holding")
    assert "cannot tell whether it holds an object" in failure.message
