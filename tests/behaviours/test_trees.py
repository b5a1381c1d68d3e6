"""The task trees on the fake backends: loaded from trees/*.yaml, ticked with the clock advanced 0.02 s per tick."""

from __future__ import annotations

from pathlib import Path

import py_trees
import pytest
from py_trees.common import Status

from frida_bt.backends.fake import make_fake_backends
from frida_bt.constants import NAMED_POSES
from frida_bt.trees import load_tree, validate_file
from frida_bt.types import Code, FailureKind, PickResult

TREES = Path(__file__).resolve().parents[2] / "trees"
DT = 0.02
FIRST_LOOK = "pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/first_look"
SECOND_LOOK = "pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/re_perceive/second_look"


def _path(node: py_trees.behaviour.Behaviour) -> str:
    names = []
    while node is not None and not getattr(node, "is_tree_root", False):
        names.append(node.name)
        node = node.parent
    return "/".join(reversed(names))


class _Visits(py_trees.visitors.VisitorBase):
    """Collects the path of every node that ran, with its last status."""

    def __init__(self) -> None:
        super().__init__(full=False)
        self.status: dict[str, Status] = {}

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        self.status[_path(behaviour)] = behaviour.status


def run_tree(name: str, params: dict | None = None, script=None, kw=None, inputs=None, max_ticks: int = 3000):
    """Load and tick a tree to its end; return (root, status, visits, kw, ticks)."""
    kw = kw or make_fake_backends(script)
    root = load_tree(TREES / name, params or {})
    tree = py_trees.trees.BehaviourTree(root)
    visits = _Visits()
    tree.add_visitor(visits)
    tree.setup(**kw)
    if inputs:
        root.set_inputs(inputs)
    for ticks in range(1, max_ticks + 1):  # noqa: B007 - returned after the loop
        tree.tick()
        if root.status in (Status.SUCCESS, Status.FAILURE):
            break
        kw["clock"].advance(DT)
    return root, root.status, visits.status, kw, ticks


def ran(visits: dict[str, Status], suffix: str) -> list[str]:
    """Return the visited paths ending in ``suffix``."""
    return [p for p in visits if p.endswith(suffix)]


@pytest.mark.parametrize("name", sorted(p.name for p in TREES.glob("*.yaml")))
def test_every_tree_validates(name: str) -> None:
    assert validate_file(TREES / name) == []


def test_pick_bottle_succeeds_with_a_pick_result() -> None:
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "close=ok~0.3;move_to_pose=ok~0.1")
    assert status is Status.SUCCESS
    result = root.outputs()["pick_result"]
    assert result.object_name == "bottle" and result.object_pick_height > 0.05 and result.grasp_score == 0.9
    world = kw["motion"].world
    assert world.held == "bottle" and world.joints == NAMED_POSES["nav_pose"]
    # the bottle is tall: the frontal config is tried first, and its best grasp holds
    assert visits[f"{FIRST_LOOK}/undisturbed/grasp_configs/frontal_first/frontal_grasps"] is Status.SUCCESS
    assert not ran(visits, "cutlery/estimate")


def test_pick_of_a_short_object_skips_frontal_grasps() -> None:
    _, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, None,
                                        kw=make_fake_backends({"objects": {"bottle": {"xy": [0.0, -0.45],
                                                                                      "size": [0.06, 0.06, 0.05]}}}))
    assert status is Status.SUCCESS
    assert visits[f"{FIRST_LOOK}/undisturbed/grasp_configs/frontal_first/frontal_grasps/suits_the_object/is_tall"] \
        is Status.FAILURE
    assert not ran(visits, "frontal_grasps/generate_grasps")
    assert visits[f"{FIRST_LOOK}/undisturbed/grasp_configs/frontal_first/top_grasps"] is Status.SUCCESS


def test_a_pick_that_will_place_tries_top_grasps_first_and_falls_back_to_frontal() -> None:
    configs = f"{FIRST_LOOK}/undisturbed/grasp_configs"
    _, status, visits, _, _ = run_tree("pick.yaml", {"object": "bottle", "first_config": "top"})
    assert status is Status.SUCCESS
    assert visits[f"{configs}/top_first/top_grasps_first"] is Status.SUCCESS
    assert not ran(visits, "frontal_grasps_after")
    # every top grasp missed: the frontal config is next, and top is not tried again
    _, status, visits, _, _ = run_tree("pick.yaml", {"object": "bottle", "first_config": "top", "max_grasps": 1},
                                       "grasps=ok,ok;close=miss,ok")
    assert status is Status.SUCCESS
    assert visits[f"{configs}/top_first/top_grasps_first"] is Status.FAILURE
    assert visits[f"{configs}/top_first/after_top/frontal_grasps_after"] is Status.SUCCESS
    # both missed: the top config is not walked a second time
    _, status, visits, _, _ = run_tree("pick.yaml", {"object": "bottle", "first_config": "top", "max_grasps": 1},
                                       "close=miss,miss,miss,miss")
    assert status is Status.FAILURE
    assert visits[f"{configs}/top_first/after_top/frontal_grasps_after"] is Status.FAILURE
    assert not ran(visits, "top_grasps")  # the frontal-first order is the other case of the switch


def _slab(size: list[float]) -> dict:
    return make_fake_backends({"objects": {"bottle": {"xy": [0.0, -0.45], "size": size}}})


def test_a_low_slab_wider_than_the_hand_is_taken_by_the_low_config_last() -> None:
    configs = f"{FIRST_LOOK}/undisturbed/grasp_configs/frontal_first"
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, None, kw=_slab([0.11, 0.11, 0.03]))
    assert status is Status.SUCCESS
    # frontal declined (low), top found nothing across 11 cm, the low config's step grasp held
    assert visits[f"{configs}/frontal_grasps/suits_the_object/is_tall"] is Status.FAILURE
    assert visits[f"{configs}/top_grasps/generate_grasps"] is Status.FAILURE
    assert visits[f"{configs}/low_grasps/is_low"] is Status.SUCCESS
    assert visits[f"{configs}/low_grasps/low_top_grasps"] is Status.SUCCESS
    assert root.outputs()["pick_result"].object_name == "bottle" and kw["motion"].world.held == "bottle"
    assert not ran(visits, "second_look")
    # top first (a pick that will place): the low config is still the last resort
    _, status, visits, _, _ = run_tree("pick.yaml", {"object": "bottle", "first_config": "top"}, None,
                                       kw=_slab([0.11, 0.11, 0.03]))
    assert status is Status.SUCCESS
    assert visits[f"{FIRST_LOOK}/undisturbed/grasp_configs/top_first/after_top/low_grasps_after/low_top_grasps"] \
        is Status.SUCCESS


def test_the_low_config_is_not_tried_on_a_tall_object_nor_before_the_others() -> None:
    configs = f"{FIRST_LOOK}/undisturbed/grasp_configs/frontal_first"
    # a 10 cm wide, 12 cm tall body: every config fails, is_low declines, the failure stays top's NO_GRASP
    root, status, visits, _, _ = run_tree("pick.yaml", {"object": "bottle"}, None, kw=_slab([0.10, 0.10, 0.12]))
    assert status is Status.FAILURE
    assert visits[f"{configs}/low_grasps/is_low"] is Status.FAILURE
    assert not ran(visits, "low_top_grasps")
    assert ran(visits, "second_look")  # NO_GRASP still earns the second look
    failure = root.last_failure()
    assert failure.code == Code.NO_GRASP
    assert failure.node == f"{SECOND_LOOK}/undisturbed/grasp_configs/frontal_first/top_grasps/generate_grasps"
    # a low body that fits the hand is taken by the top config: the low one is not reached
    _, status, visits, _, _ = run_tree("pick.yaml", {"object": "bottle"}, None, kw=_slab([0.05, 0.05, 0.03]))
    assert status is Status.SUCCESS
    assert visits[f"{configs}/top_grasps"] is Status.SUCCESS
    assert not ran(visits, "low_grasps")


def test_pick_fork_takes_the_cutlery_path() -> None:
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "fork"}, "guarded_descent=ok~0.5")
    assert status is Status.SUCCESS
    assert ran(visits, "pick_or_recover/cutlery_or_gpd/cutlery/estimate/flat_grasp")
    assert visits["pick/pick_or_recover/cutlery_or_gpd/cutlery/flat_attempts/as_estimated/from_pre_grasp/take/descent_limit/"
                  "guarded_descent"] is Status.SUCCESS
    assert not ran(visits, "first_look/find_object")
    world = kw["motion"].world
    assert world.held == "fork" and "flat_grasp" in world.calls and "grasps" not in world.calls
    assert root.outputs()["pick_result"].object_name == "fork"


def test_cutlery_falls_back_to_the_turned_grasp() -> None:
    _, status, visits, kw, _ = run_tree("pick.yaml", {"object": "knife"}, "close=slip,ok")
    assert status is Status.SUCCESS
    attempts = "pick/pick_or_recover/cutlery_or_gpd/cutlery/flat_attempts/{}/from_pre_grasp/take/holding"
    # the first include failed at the check, the second (turned 180 deg) held
    assert visits[attempts.format("as_estimated")] is Status.FAILURE
    assert visits[attempts.format("turned_180")] is Status.SUCCESS
    assert kw["motion"].world.held == "knife"


def test_detection_misses_are_retried() -> None:
    _, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "detect=miss*2,ok")
    assert status is Status.SUCCESS
    assert kw["motion"].world.calls.count("detect") == 3


def test_an_absent_object_fails_not_found_in_a_safe_pose() -> None:
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "banana"})
    assert status is Status.FAILURE
    failure = root.last_failure()
    assert (failure.kind, failure.code) == (FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND)
    assert failure.node.endswith("find_object/detect_and_cluster/detect")
    world = kw["motion"].world
    assert world.calls.count("detect") == 3
    assert world.joints == NAMED_POSES["nav_pose"] and world.held is None and not world.scene
    assert visits["pick/pick_or_recover/on_failure"] is Status.FAILURE


def test_exhausted_grasp_candidates_fail_with_a_code() -> None:
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "close=slip")
    assert status is Status.FAILURE
    assert root.last_failure().code == Code.CANDIDATES_EXHAUSTED
    assert root.last_failure().node == f"{SECOND_LOOK}/undisturbed/grasp_configs/frontal_first/top_grasps/grasps"
    world = kw["motion"].world
    # two looks, each 5 frontal + 5 top-down candidates, each recovered
    assert world.calls.count("close") == 20 and world.calls.count("pick_cloud") == 2
    assert world.joints == NAMED_POSES["nav_pose"] and not world.attached


def test_exhausted_candidates_re_perceive_once_and_pick_from_the_fresh_cluster() -> None:
    # the first look's 10 candidates close on nothing; the second look's first candidate holds
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "close=slip*10,ok")
    assert status is Status.SUCCESS
    calls = kw["motion"].world.calls
    assert calls.count("pick_cloud") == 2
    # each look detects once, and after each of the 10 empty closes the bottle is looked at again (unmoved)
    assert calls.count("detect") == 2 + 10
    assert calls.count("grasps") == 3  # frontal and top on the first look, frontal on the second
    assert visits[f"{SECOND_LOOK}/undisturbed/grasp_configs/frontal_first/frontal_grasps"] is Status.SUCCESS
    assert kw["motion"].world.held == "bottle"


def test_a_collision_stops_the_walk_and_the_second_look_starts_from_a_fresh_cluster() -> None:
    # candidate 1's pre-grasp is blocked in physics: the other 9 stale candidates are not tried
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "move_to_pose=fail:COLLISION,ok")
    assert status is Status.SUCCESS
    calls = kw["motion"].world.calls
    assert calls.count("pick_cloud") == 2 and calls.count("grasps") == 2  # one frontal generation per look
    assert visits[f"{FIRST_LOOK}/undisturbed"] is Status.FAILURE
    assert not ran(visits, f"{FIRST_LOOK}/undisturbed/grasp_configs/frontal_first/top_grasps/generate_grasps")
    assert visits[f"{SECOND_LOOK}/undisturbed/grasp_configs/frontal_first/frontal_grasps"] is Status.SUCCESS


def test_an_empty_close_looks_again_and_an_unmoved_object_keeps_the_walk_going() -> None:
    # candidate 1 shuts on nothing; from table_stare the bottle is seen where it was: candidate 2 holds
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "close=slip,ok")
    assert status is Status.SUCCESS
    calls = kw["motion"].world.calls
    assert calls.count("pick_cloud") == 1 and calls.count("close") == 2 and calls.count("detect") == 2
    look = calls.index("detect", calls.index("close") + 1)
    assert calls[look - 1] == "move_joints"  # to table_stare, where the cluster's detection was made
    assert [visits[p] for p in ran(visits, "still_there/object_unmoved")] == [Status.SUCCESS]
    assert visits[f"{FIRST_LOOK}/undisturbed"] is Status.SUCCESS and not ran(visits, "second_look")


@pytest.mark.parametrize(("seen", "leaf"), [("far", "still_there/object_unmoved"), ("miss", "gone/object_gone")])
def test_an_object_that_moved_without_a_contact_stops_the_walk(seen: str, leaf: str) -> None:
    # candidate 1 shuts on nothing (no contact recorded) and the bottle is then seen elsewhere (far) or
    # not at all (miss): the 9 stale candidates are not tried, the second look starts from a fresh cluster
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, f"close=slip,ok;object_unmoved={seen}")
    assert status is Status.SUCCESS
    calls = kw["motion"].world.calls
    assert calls.count("close") == 2 and calls.count("pick_cloud") == 2 and calls.count("grasps") == 2
    assert [visits[p] for p in ran(visits, leaf)] == [Status.FAILURE]
    assert visits[f"{FIRST_LOOK}/undisturbed"] is Status.FAILURE
    assert visits[f"{SECOND_LOOK}/undisturbed/grasp_configs/frontal_first/frontal_grasps"] is Status.SUCCESS


def test_an_approach_that_failed_to_plan_is_not_looked_at() -> None:
    # only a close that did not hold (GRASP_FAILED at holding) looks again: a plan that failed moved nothing
    _, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "pre_grasp=fail:PLAN_FAILED,ok")
    assert status is Status.SUCCESS and kw["motion"].world.calls.count("detect") == 1
    assert not ran(visits, "look_again")


def test_a_detection_failure_gets_no_second_look() -> None:
    _, status, visits, kw, _ = run_tree("pick.yaml", {"object": "banana"})
    assert status is Status.FAILURE
    assert visits["pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/re_perceive/grasping_failed"] is Status.FAILURE
    assert not ran(visits, "second_look") and kw["motion"].world.calls.count("detect") == 3


def test_a_failed_attempt_detaches_only_what_it_attached() -> None:
    # candidate 1 closes on nothing (never attached); candidate 2 slips during the lift (attached)
    _, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "close=slip,ok;state=ok,ok,slip,ok")
    assert status is Status.SUCCESS
    calls = kw["motion"].world.calls
    assert calls.count("attach") == 2 and calls.count("detach") == 1


def test_no_grasp_at_all_fails_no_grasp() -> None:
    root, status, *_ = run_tree("pick.yaml", {"object": "bottle"}, "grasps=miss")
    assert status is Status.FAILURE and root.last_failure().code == Code.NO_GRASP


def test_scan_environment_sweeps_instead_of_clearing() -> None:
    _, status, visits, kw, _ = run_tree("pick.yaml", {"object": "can", "scan_environment": True})
    assert status is Status.SUCCESS
    calls = kw["motion"].world.calls
    assert calls.count("update_octomap") == 4 and "clear_octomap" not in calls


def test_a_failed_return_fails_the_pick_as_not_returned_holding_the_object() -> None:
    root, status, visits, kw, _ = run_tree("pick.yaml", {"object": "bottle"}, "move_joints=ok,fail:PLAN_FAILED")
    assert status is Status.FAILURE
    failure = root.last_failure()
    assert failure.code == Code.NOT_RETURNED and failure.node.endswith("stay_or_return/not_returned")
    world = kw["motion"].world
    assert world.calls.count("move_joints") == 1 + 5  # table_stare, then 5 return tries; no safe-pose tries
    assert world.held == "bottle" and "bottle" in world.attached  # still held, still in the planning scene
    assert root.outputs()["pick_result"].object_name == "bottle"  # the result is kept
    assert visits["pick/pick_or_recover/on_failure"] is Status.FAILURE
    assert "pick/pick_or_recover/on_failure/safe_pose/remove_collision_objects" not in visits


def _picked(obj: str = "bottle"):
    kw = make_fake_backends()
    root, status, *_ = run_tree("pick.yaml", {"object": obj}, kw=kw)
    assert status is Status.SUCCESS
    return kw, root.outputs()["pick_result"]


def test_place_puts_the_held_object_on_the_table() -> None:
    kw, held = _picked()
    root, status, visits, _, _ = run_tree("place.yaml", {}, kw=kw, inputs={"pick_result": held})
    assert status is Status.SUCCESS, root.last_failure()
    world = kw["motion"].world
    bottle = world.objects["bottle"]
    assert world.held is None and bottle.centroid[2] == pytest.approx(0.10)  # standing on the table
    assert visits["place/object_on_table"] is Status.SUCCESS


def test_place_close_to_an_object_on_a_side() -> None:
    kw, held = _picked()
    _, status, _, _, _ = run_tree("place.yaml", {"close_to": "can", "side": "left"}, kw=kw,
                                  inputs={"pick_result": held})
    assert status is Status.SUCCESS
    world = kw["motion"].world
    can, bottle = world.objects["can"].centroid, world.objects["bottle"].centroid
    assert bottle[0] > can[0] + 0.05  # the robot faces -y, so its left is +x


def test_place_walks_the_points_and_the_heights() -> None:
    kw, held = _picked()
    # place point 1: above ok, both descents fail; point 2: above ok, first descent ok
    script = "move_to_pose=ok,fail:IK_FAILED,fail:IK_FAILED,ok"
    kw["motion"].world.script = make_fake_backends(script)["motion"].world.script
    _, status, visits, _, _ = run_tree("place.yaml", {}, kw=kw, inputs={"pick_result": held})
    assert status is Status.SUCCESS
    assert kw["motion"].world.calls.count("snap_to_plane") == 2


def test_place_without_a_reachable_point_fails_no_place_point() -> None:
    kw, held = _picked()
    kw["motion"].world.script = make_fake_backends("move_to_pose=fail:IK_FAILED")["motion"].world.script
    root, status, *_ = run_tree("place.yaml", {}, kw=kw, inputs={"pick_result": held})
    assert status is Status.FAILURE and root.last_failure().code == Code.NO_PLACE_POINT


def test_pour_picks_then_pours_and_rights_the_container() -> None:
    root, status, visits, kw, ticks = run_tree("pour.yaml", {"object": "cup", "hold": 1.0})
    assert status is Status.SUCCESS, root.last_failure()
    assert ran(visits, "get_container/pick/pick_or_recover/cutlery_or_gpd/gpd_pick/make_pick_result")
    world = kw["motion"].world
    assert world.held == "cup" and world.joints == NAMED_POSES["table_stare"]
    assert ticks >= 50  # the 1 s hold on the sim clock


def test_pour_with_the_object_already_grasped_skips_the_pick() -> None:
    kw, _ = _picked("cup")
    picks = kw["motion"].world.calls.count("grasps")
    _, status, visits, _, _ = run_tree("pour.yaml", {"object": "cup", "object_already_grasped": True}, kw=kw)
    assert status is Status.SUCCESS
    assert kw["motion"].world.calls.count("grasps") == picks
    assert visits["pour/get_container/already_held"] is Status.SUCCESS


def test_manipulation_pick_and_place_passes_the_pick_result_by_key() -> None:
    root, status, visits, kw, _ = run_tree("manipulation.yaml", {"task_type": "pick_and_place", "object": "can"})
    assert status is Status.SUCCESS, root.last_failure()
    result = root.outputs()["pick_result"]
    assert isinstance(result, PickResult) and result.object_name == "can"
    assert kw["motion"].world.held is None and kw["motion"].world.objects["can"].centroid[2] == pytest.approx(0.06)


@pytest.mark.parametrize("task, params", [("pick", {"object": "bottle"}), ("pour", {"object": "mug"})])
def test_manipulation_dispatches_on_task_type(task: str, params: dict) -> None:
    root, status, visits, kw, _ = run_tree("manipulation.yaml", {"task_type": task, **params})
    assert status is Status.SUCCESS, root.last_failure()
    assert visits[f"manipulation/{task}_task"] is Status.SUCCESS
    assert not ran(visits, "pick_and_place_task/is_pick_and_place") or task != "pick"


def test_manipulation_reports_the_failing_branch_code() -> None:
    root, status, *_ = run_tree("manipulation.yaml", {"task_type": "pick", "object": "banana"})
    assert status is Status.FAILURE and root.last_failure().code == Code.OBJECT_NOT_FOUND


def test_go_to_hand_tries_stand_off_directions() -> None:
    # the first two directions are unreachable: the third wins
    root, status, visits, kw, _ = run_tree("go_to_hand.yaml", {"point": [0.1, -0.5, 0.35]},
                                           "move_to_pose=fail:IK_FAILED*2,ok")
    assert status is Status.SUCCESS
    assert visits["go_to_hand/reach_hand/right_20"] is Status.SUCCESS
    tcp = kw["motion"].world.tcp
    assert tcp is not None and tcp.position[2] == pytest.approx(0.35)


def test_same_seed_same_run() -> None:
    a = run_tree("pick.yaml", {"object": "bottle"}, kw=make_fake_backends(None, seed=3))
    b = run_tree("pick.yaml", {"object": "bottle"}, kw=make_fake_backends(None, seed=3))
    assert a[0].outputs()["pick_result"] == b[0].outputs()["pick_result"]
    assert a[3]["motion"].world.calls == b[3]["motion"].world.calls


def test_a_stuck_guarded_descent_times_out_on_the_run_clock() -> None:
    root, status, visits, kw, ticks = run_tree("pick.yaml", {"object": "spoon"}, "guarded_descent=hang")
    assert status is Status.FAILURE
    failure = root.last_failure()
    assert (failure.kind, failure.code) == (FailureKind.TIMEOUT, Code.TIMEOUT)
    assert ticks >= 2 * 16.0 / DT  # both flat attempts waited their 16 s
    assert kw["motion"].world.joints == NAMED_POSES["nav_pose"]


def test_stopping_a_running_pick_cancels_the_running_job() -> None:
    kw = make_fake_backends("move_to_pose=hang")
    root = load_tree(TREES / "pick.yaml", {"object": "bottle"})
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup(**kw)
    jobs = []
    real = kw["motion"].move_to_pose
    kw["motion"].move_to_pose = lambda pose, options: jobs.append(real(pose, options)) or jobs[-1]
    for _ in range(5):
        tree.tick()
        kw["clock"].advance(DT)
    assert root.status is Status.RUNNING and len(jobs) == 1
    root.stop(Status.INVALID)
    root.stop(Status.INVALID)
    assert jobs[0].poll().value == "CANCELED"


def test_the_attempt_subtrees_run_alone_with_their_inputs() -> None:
    kw = make_fake_backends()
    p, g = kw["perception"], kw["grasping"]
    target = p.detect("can")
    target.poll()
    cluster = p.pick_cloud("can", target.result().point)
    cluster.poll()
    grasps = g.grasps(cluster.result(), "top", 5)
    grasps.poll()
    motion = kw["motion"]
    motion.add_objects(cluster.result().primitives).poll()
    _, status, *_ = run_tree("grasp_attempt.yaml", kw=kw,
                             inputs={"grasp": grasps.result()[0], "target": target.result()})
    assert status is Status.SUCCESS and motion.world.held == "can"
    flat = p.flat_grasp("spoon", 10)
    flat.poll()
    kw["gripper"].open().poll()
    _, status, *_ = run_tree("flat_attempt.yaml", {"turn": 180.0}, kw=kw, inputs={"flat_pose": flat.result()})
    assert status is Status.SUCCESS and motion.world.held == "spoon"


def test_last_failure_says_nothing_after_a_success() -> None:
    # the first candidate slips and the second holds: a failure was recorded, then recovered from
    root, status, visits, _, _ = run_tree("pick.yaml", {"object": "bottle"}, "close=slip,ok")
    assert status is Status.SUCCESS and ran(visits, "back_off")
    assert root.last_failure() is None
