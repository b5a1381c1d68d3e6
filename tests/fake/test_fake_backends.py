"""The fake backends: script grammar, latency on the sim clock, a coherent world, determinism."""

from __future__ import annotations

import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.fake import make_fake_backends
from frida_bt.backends.fake.script import Outcome, parse
from frida_bt.clock import SimClock
from frida_bt.errors import BackendError, UsageError
from frida_bt.types import Code, FailureKind, MotionOptions, PlaceRequest, Point, Pose

DOWN = (0.0, 1.0, 0.0, 0.0)  # grasp frame pointing down


def _ok(job):
    assert job.poll() is JobStatus.SUCCEEDED, job.failure
    return job.result()


def test_parse_the_documented_example() -> None:
    calls, options = parse("detect=miss*2,ok;close_gripper=ok~0.5;move_to_pose=fail:PLAN_FAILED")
    assert calls == {
        "detect": [Outcome("miss"), Outcome("miss"), Outcome("ok")],
        "close": [Outcome("ok", latency=0.5)],
        "move_to_pose": [Outcome("fail", "PLAN_FAILED")],
    }
    assert options == {}


def test_parse_repeat_and_latency_in_either_order() -> None:
    calls, _ = parse("open=ok~0.2*2,slip*1~0.1")
    assert calls["open"] == [Outcome("ok", latency=0.2)] * 2 + [Outcome("slip", latency=0.1)]


@pytest.mark.parametrize("script, message", [
    ("detect/x=ok;detect/x=miss", "'detect/x' is scripted twice"),
    ("de tect=ok", "'de tect' is neither a call"),
    ("detect=nope", "bad outcome 'nope' for detect"),
    ("detect=fail", "'fail' needs a code"),
    ("detect=miss:NO_GRASP", "other kinds take none"),
    ("detect", "'detect' is not CALL=OUTCOMES"),
])
def test_bad_scripts_are_usage_errors(script: str, message: str) -> None:
    with pytest.raises(UsageError, match=None) as err:
        make_fake_backends(script)
    assert message in str(err.value)


def test_outcomes_apply_in_order_and_the_last_repeats() -> None:
    p = make_fake_backends("detect=miss,ok,fail:TIMEOUT")["perception"]
    statuses = [p.detect("can").poll() for _ in range(4)]
    assert statuses == [JobStatus.FAILED, JobStatus.SUCCEEDED, JobStatus.FAILED, JobStatus.FAILED]
    job = p.detect("can")
    job.poll()
    assert (job.failure.kind, job.failure.code) == (FailureKind.TIMEOUT, Code.TIMEOUT)


def test_miss_means_the_calls_nothing_failure() -> None:
    kw = make_fake_backends("pick_cloud=miss;grasps=miss;place_points=miss;move_to_pose=miss")
    target = _ok(kw["perception"].detect("can"))
    codes = []
    for job in (kw["perception"].pick_cloud("can", target.point),
                kw["motion"].move_to_pose(Pose((0.0, -0.4, 0.3)), MotionOptions())):
        job.poll()
        codes.append(job.failure.code)
    assert codes == [Code.NO_CLUSTER, Code.IK_FAILED]


def test_latency_is_in_sim_seconds() -> None:
    kw = make_fake_backends("open=ok~0.1")
    clock: SimClock = kw["clock"]
    job = kw["gripper"].open()
    seen = []
    for _ in range(7):
        seen.append(job.poll())
        clock.advance(0.02)
    assert seen == [JobStatus.RUNNING] * 5 + [JobStatus.SUCCEEDED] * 2


def test_hang_runs_until_canceled_and_raise_raises() -> None:
    kw = make_fake_backends("close=hang;open=raise")
    job = kw["gripper"].close()
    kw["clock"].advance(100.0)
    assert job.poll() is JobStatus.RUNNING
    job.cancel()
    job.cancel()
    assert job.poll() is JobStatus.CANCELED and job.failure.code == Code.CANCELED
    with pytest.raises(BackendError, match="scripted exception"):
        kw["gripper"].open()


def test_closing_at_an_object_holds_it_and_it_moves_with_the_gripper() -> None:
    kw = make_fake_backends()
    motion, gripper, world = kw["motion"], kw["gripper"], kw["motion"].world
    _ok(motion.move_to_pose(Pose((0.15, -0.40, 0.10), DOWN), MotionOptions()))  # into the can
    state = _ok(gripper.close())
    assert state.contact and state.width == pytest.approx(0.066) and world.held == "can"
    _ok(motion.move_to_pose(Pose((0.15, -0.40, 0.20), DOWN), MotionOptions()))
    assert world.objects["can"].centroid[2] == pytest.approx(0.16)
    seen = _ok(kw["perception"].detect("can"))
    assert seen.point.xyz[2] == pytest.approx(0.16)  # re-detection sees it lifted
    _ok(gripper.open())
    assert world.held is None and world.objects["can"].centroid[2] == pytest.approx(0.06)  # back on the table


def test_closing_in_the_air_and_slipping_report_no_contact() -> None:
    kw = make_fake_backends("close=ok,slip")
    motion, gripper = kw["motion"], kw["gripper"]
    _ok(motion.move_to_pose(Pose((0.0, -0.3, 0.4), DOWN), MotionOptions()))
    assert not _ok(gripper.close()).contact
    _ok(motion.move_to_pose(Pose((0.15, -0.40, 0.10), DOWN), MotionOptions()))
    slipped = _ok(gripper.close())
    assert (slipped.contact, slipped.width) == (False, 0.0) and motion.world.held is None


def test_motion_refuses_poses_out_of_reach_or_below_the_table() -> None:
    motion = make_fake_backends()["motion"]
    far = motion.move_to_pose(Pose((0.0, -1.2, 0.2), DOWN), MotionOptions())
    low = motion.move_to_pose(Pose((0.0, -0.4, -0.05), DOWN), MotionOptions())
    far.poll(), low.poll()
    assert (far.failure.code, low.failure.code) == (Code.IK_FAILED, Code.COLLISION)


def test_guarded_descent_stops_on_the_highest_surface() -> None:
    kw = make_fake_backends()
    motion = kw["motion"]
    _ok(motion.move_to_pose(Pose((0.15, -0.40, 0.30), DOWN), MotionOptions()))  # above the 12 cm can
    d = _ok(motion.guarded_descent(0.02, 0.3))
    assert d.contact and d.descended == pytest.approx(0.18) and d.contact_z == pytest.approx(0.12)
    _ok(motion.move_to_pose(Pose((0.3, -0.3, 0.30), DOWN), MotionOptions()))  # above bare table
    miss = _ok(motion.guarded_descent(0.02, 0.1))
    assert (miss.contact, miss.descended) == (False, 0.1)


def test_grasps_are_five_ranked_and_configs_differ() -> None:
    kw = make_fake_backends()
    target = _ok(kw["perception"].detect("bottle"))
    cluster = _ok(kw["perception"].pick_cloud("bottle", target.point))
    top = _ok(kw["grasping"].grasps(cluster, "top", 10))
    frontal = _ok(kw["grasping"].grasps(cluster, "frontal", 3))
    assert [g.score for g in top] == [0.9, 0.8, 0.7, 0.6, 0.5] and len(frontal) == 3
    assert all(g.approach == (0.0, 0.0, -1.0) for g in top)
    assert all(abs(g.approach[2]) < 1e-9 for g in frontal)
    assert {p.id for p in cluster.primitives} >= {"table", "bottle", "other_0"}


def test_flat_grasp_wants_an_elongated_flat_object() -> None:
    p = make_fake_backends()["perception"]
    pose = _ok(p.flat_grasp("fork", 10))
    assert pose.position == (0.12, -0.55, 0.003)
    job = p.flat_grasp("bottle", 10)
    job.poll()
    assert job.failure.code == Code.NOT_ELONGATED


def test_place_points_are_free_and_follow_the_request() -> None:
    kw = make_fake_backends()
    plane = _ok(kw["perception"].place_cloud(PlaceRequest()))
    closest = _ok(kw["placing"].place_points(plane, PlaceRequest(), 3))
    assert len(closest) == 3 and closest[0].xyz == (0.0, -0.3, 0.0)
    can = Point((0.15, -0.40, 0.06))
    right = _ok(kw["placing"].place_points(plane, PlaceRequest(close_point=can, side="right"), 1))[0]
    assert right.xyz[0] < 0.15 - 0.033 - 0.07  # on the robot's right (-x), clear of the can
    snapped = _ok(kw["placing"].snap_to_plane(Point((0.1, -0.5, 0.3)), plane))
    assert snapped.xyz == (0.1, -0.5, 0.0)


def test_custom_objects_replace_the_scene() -> None:
    kw = make_fake_backends({"objects": {"box": {"xy": [0.1, -0.5], "size": [0.05, 0.05, 0.1]}},
                             "calls": {"detect": "ok"}, "latency": {"detect": 0.04}})
    job = kw["perception"].detect("box")
    assert job.poll() is JobStatus.RUNNING
    kw["clock"].advance(0.04)
    assert _ok(job).point.xyz == (0.1, -0.5, 0.05)
    miss = kw["perception"].detect("bottle")
    kw["clock"].advance(0.04)
    miss.poll()
    assert miss.failure.code == Code.OBJECT_NOT_FOUND


def test_same_seed_same_cluster() -> None:
    def cluster(seed):
        kw = make_fake_backends(seed=seed)
        t = _ok(kw["perception"].detect("cup"))
        return _ok(kw["perception"].pick_cloud("cup", t.point)).points

    assert (cluster(1) == cluster(1)).all() and not (cluster(1) == cluster(2)).all()
