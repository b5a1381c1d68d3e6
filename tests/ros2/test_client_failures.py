"""The ros2 client against servers that are absent, silent, killed, rejecting or aborting.

Real rclpy in two processes on loopback: the client (this process) and a purpose-built server
(stub_servers.py, a child under a hard timeout).  Every test asserts the failure's kind and code,
and that no goal is left running on the client.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.ros
pytest.importorskip("rclpy", reason="ROS 2 is not installed")
pytest.importorskip("frida_interfaces.action", reason="frida_interfaces is not built")

from frida_bt.backends.base import JobStatus  # noqa: E402
from frida_bt.backends.ros2.bundle import make_ros2_backends  # noqa: E402
from frida_bt.backends.ros2.calls import RECHECK_S  # noqa: E402
from frida_bt.runtime import run  # noqa: E402
from frida_bt.types import Code, FailureKind, MotionOptions  # noqa: E402

STUB = Path(__file__).with_name("stub_servers.py")
SHORT_LEASE = Path(__file__).with_name("short_lease.xml")
"""A Fast DDS profile whose participants announce a 2 s lease: a peer that dies is dropped from the
graph 2 s after its last announcement instead of Fast DDS's default 20 s."""
GUARD_S = 60.0
"""No poll loop here waits longer than this, wall seconds: a hang fails the test instead of the suite."""
FAST = {"discovery": 20.0, "quick": 20.0, "motion": 20.0, "accept": 10.0}
SHORT = {"quick": 1.5, "motion": 2.0}
"""Deadlines of the tests: generous, since on a loaded machine (load 15 on 2 cores) a fresh participant
took over 3 s to see the server; the timeout tests use SHORT answer deadlines so that they end quickly
(a server that never answers times out whatever the speed)."""

TREE = """\
tree: probe
description: one move, then one detection
root:
  sequence:
    name: probe
    children:
      - move_joints: {name: home, pose: table_stare}
      - detect: {label: bottle}
"""


@pytest.fixture
def bundle(ros_domain: int) -> Any:
    """A ros2 bundle against FRIDA-only servers (no frida_bt extensions), closed after the test."""
    made: list[dict[str, Any]] = []

    def make(**deadlines: float) -> dict[str, Any]:
        kwargs = make_ros2_backends(clock="wall", extensions=False, deadlines={**FAST, **deadlines})
        made.append(kwargs)
        return kwargs

    yield make
    for kwargs in made:
        kwargs["ros2_node"].close()


def _stub(ros_processes: Any, mode: str, env: dict[str, str] | None = None) -> Any:
    child = ros_processes.python(STUB, mode, name=f"stub-{mode}", timeout=120.0, env=env)
    assert child.wait_for_output("READY", 60.0), child.describe()
    return child


def _finish(job: Any, guard: float = GUARD_S) -> tuple[JobStatus, float]:
    t0 = time.monotonic()
    while job.poll() is JobStatus.RUNNING:
        assert time.monotonic() - t0 < guard, f"{job.name} still running after {guard} s"
        time.sleep(0.01)
    return job.poll(), time.monotonic() - t0


def _until_goal_seen(stub: Any, job: Any) -> None:
    """Poll ``job`` until the server says it has the goal."""
    t0 = time.monotonic()
    while "GOAL" not in stub.output():
        assert job.poll() is JobStatus.RUNNING, job.failure
        assert time.monotonic() - t0 < GUARD_S
        time.sleep(0.01)


def _tree(tmp_path: Path) -> Path:
    path = tmp_path / "probe.yaml"
    path.write_text(TREE)
    return path


def _no_goal_running(kwargs: dict[str, Any]) -> None:
    assert kwargs["motion"].caller.cancel_goals() == 0


def test_absent_server_fails_the_leaf_with_backend_unavailable(bundle: Any, tmp_path: Path) -> None:
    kwargs = bundle(discovery=1.0)
    t0 = time.monotonic()
    result = run(_tree(tmp_path), backends=kwargs)
    elapsed = time.monotonic() - t0
    assert result.status == "FAILURE"
    assert (result.failure.kind, result.failure.code, result.failure.node) == (
        FailureKind.EXECUTION, Code.BACKEND_UNAVAILABLE, "probe/home")
    assert "/manipulation/move_joints_action_server" in result.failure.message
    assert elapsed < 30.0  # 1 s of discovery wait, and never a hang
    _no_goal_running(kwargs)


def test_an_endpoint_found_absent_is_rechecked_briefly(bundle: Any) -> None:
    kwargs = bundle(discovery=2.0, recheck=0.3)
    first = kwargs["motion"].clear_octomap()
    assert _finish(first)[0] is JobStatus.FAILED and "after 2 s" in first.failure.message
    again = kwargs["motion"].clear_octomap()
    assert _finish(again)[0] is JobStatus.FAILED
    assert again.failure.code == Code.BACKEND_UNAVAILABLE and "after 0.3 s" in again.failure.message
    other = kwargs["perception"].detect("bottle")  # another endpoint still gets the full wait
    assert _finish(other)[0] is JobStatus.FAILED and "after 2 s" in other.failure.message


def test_silent_service_fails_the_leaf_with_timeout(bundle: Any, ros_processes: Any, tmp_path: Path) -> None:
    stub = _stub(ros_processes, "silent")
    kwargs = bundle(**SHORT)
    job = kwargs["perception"].detect("bottle")
    status, _ = _finish(job)
    assert status is JobStatus.FAILED
    assert (job.failure.kind, job.failure.code) == (FailureKind.TIMEOUT, Code.TIMEOUT)
    assert "/vision/detection_handler" in job.failure.message
    assert "REQUEST" in stub.output()  # it was sent and not answered
    _no_goal_running(kwargs)


def test_silent_action_times_out_and_the_goal_is_cancelled_on_the_server(bundle: Any, ros_processes: Any) -> None:
    stub = _stub(ros_processes, "silent")
    kwargs = bundle(**SHORT)
    job = kwargs["motion"].move_joints([0.0] * 6, MotionOptions())
    status, _ = _finish(job)
    assert status is JobStatus.FAILED
    assert (job.failure.kind, job.failure.code) == (FailureKind.TIMEOUT, Code.TIMEOUT)
    assert stub.wait_for_output("CANCELED", 30.0), stub.describe()
    _no_goal_running(kwargs)


def test_tree_with_silent_server_times_out_at_that_leaf(bundle: Any, ros_processes: Any, tmp_path: Path) -> None:
    _stub(ros_processes, "silent")
    result = run(_tree(tmp_path), backends=bundle(**SHORT))
    assert result.failure is not None
    assert (result.failure.code, result.failure.node) == (Code.TIMEOUT, "probe/home")


def test_cancel_reaches_the_server_once(bundle: Any, ros_processes: Any) -> None:
    stub = _stub(ros_processes, "silent")
    kwargs = bundle(motion=60.0)
    job = kwargs["motion"].move_to_pose(_pose(), MotionOptions(planner_id="cartesian"))
    _until_goal_seen(stub, job)
    job.cancel()
    job.cancel()  # idempotent
    assert job.poll() is JobStatus.CANCELED and job.failure.code == Code.CANCELED
    assert stub.wait_for_output("CANCELED", 30.0), stub.describe()
    assert stub.output().count("CANCEL_REQUESTED") == 1
    _no_goal_running(kwargs)


def test_stop_cancels_every_open_goal(bundle: Any, ros_processes: Any) -> None:
    stub = _stub(ros_processes, "silent")
    kwargs = bundle(motion=60.0)
    job = kwargs["motion"].move_joints([0.0] * 6, MotionOptions())
    _until_goal_seen(stub, job)
    kwargs["motion"].stop()
    assert job.poll() is JobStatus.CANCELED
    assert stub.wait_for_output("CANCELED", 30.0), stub.describe()
    _no_goal_running(kwargs)


def test_cancelled_run_cancels_the_goal_on_the_server(bundle: Any, ros_processes: Any, tmp_path: Path) -> None:
    stub = _stub(ros_processes, "silent")
    kwargs = bundle(motion=60.0)
    cancel = threading.Event()

    def on_tick(view: Any) -> None:
        if "GOAL" in stub.output():
            cancel.set()

    result = run(_tree(tmp_path), backends=kwargs, cancel=cancel, on_tick=on_tick)
    assert (result.failure.kind, result.failure.code) == (FailureKind.CANCELED, Code.CANCELED)
    assert stub.wait_for_output("CANCELED", 30.0), stub.describe()
    _no_goal_running(kwargs)


def test_server_killed_mid_goal_is_server_lost(bundle: Any, ros_processes: Any) -> None:
    # The server announces a 2 s lease (Fast DDS's default is 20 s): its death is noticed in ~2 s.
    stub = _stub(ros_processes, "silent", env={"FASTDDS_DEFAULT_PROFILES_FILE": str(SHORT_LEASE)})
    kwargs = bundle(motion=GUARD_S)  # the deadline is far: the loss must be noticed on its own
    job = kwargs["motion"].move_joints([0.0] * 6, MotionOptions())
    _until_goal_seen(stub, job)
    stub.kill()  # SIGKILL by its pid; the fixture cleans its shared memory
    status, waited = _finish(job, guard=GUARD_S - 5.0)
    assert status is JobStatus.FAILED, waited
    assert (job.failure.kind, job.failure.code) == (FailureKind.EXECUTION, Code.SERVER_LOST)
    _no_goal_running(kwargs)
    # the endpoint was discovered before: once gone it is waited for only the recheck, not a full
    # discovery (a tree's failure path after the loss then ends in seconds)
    again = kwargs["motion"].move_joints([0.0] * 6, MotionOptions())
    assert _finish(again)[0] is JobStatus.FAILED
    assert again.failure.code == Code.BACKEND_UNAVAILABLE and f"after {RECHECK_S:g} s" in again.failure.message


@pytest.mark.parametrize("mode,kind,code", [
    ("reject", FailureKind.EXECUTION, Code.GOAL_REJECTED),
    ("abort", FailureKind.PLANNING, Code.IK_FAILED),  # aborted with success -31, MoveIt's NO_IK_SOLUTION
])
def test_refused_goal_fails_with_its_code(bundle: Any, ros_processes: Any, mode: str, kind: FailureKind,
                                          code: str) -> None:
    _stub(ros_processes, mode)
    kwargs = bundle()
    job = kwargs["motion"].move_to_pose(_pose(), MotionOptions())
    assert _finish(job)[0] is JobStatus.FAILED
    assert (job.failure.kind, job.failure.code) == (kind, code)
    _no_goal_running(kwargs)


def test_goal_succeeds_and_joints_come_from_joint_states(bundle: Any, ros_processes: Any) -> None:
    _stub(ros_processes, "ok")
    kwargs = bundle()
    job = kwargs["motion"].move_joints([0.0] * 6, MotionOptions(velocity=0.3))
    assert _finish(job)[0] is JobStatus.SUCCEEDED, job.failure
    assert kwargs["motion"].joints() == pytest.approx((0.1,) * 6)
    _no_goal_running(kwargs)


def test_gripper_state_is_the_joint_states_entry_after_the_answer(bundle: Any, ros_processes: Any) -> None:
    stub = _stub(ros_processes, "ok")
    kwargs = bundle()
    job = kwargs["gripper"].close()
    assert _finish(job)[0] is JobStatus.SUCCEEDED, job.failure
    state = job.result()
    assert (state.width, state.contact, state.closed) == (pytest.approx(0.04), True, False)
    assert "GRIPPER close" in stub.output()


def test_clock_is_ros_time_when_clock_is_published(ros_domain: int, ros_processes: Any) -> None:
    from frida_bt.backends.ros2.node import CLOCK_STALE_S

    _stub(ros_processes, "ok")
    kwargs = make_ros2_backends(extensions=False, deadlines=FAST)
    try:
        clock = kwargs["clock"]
        assert clock.use_sim_time
        first = clock.now()
        assert first >= 100.0  # the stub's /clock, not this process's wall time
        # the stub publishes at 50 Hz; waiting less than CLOCK_STALE_S means a new /clock message moved it
        deadline = time.monotonic() + 0.9 * CLOCK_STALE_S
        while clock.now() <= first and time.monotonic() < deadline:
            time.sleep(0.02)
        assert clock.now() > first
    finally:
        kwargs["ros2_node"].close()


def test_clock_goes_on_when_the_server_stops_publishing(ros_domain: int, ros_processes: Any) -> None:
    from frida_bt.backends.ros2.node import CLOCK_STALE_S

    stub = _stub(ros_processes, "ok")
    kwargs = make_ros2_backends(extensions=False, deadlines=FAST)
    try:
        clock = kwargs["clock"]
        assert clock.use_sim_time
        stub.kill()
        at_kill = clock.now()
        time.sleep(CLOCK_STALE_S + 1.5)
        assert clock.now() >= at_kill + 1.0  # a wait on the clock still ends
    finally:
        kwargs["ros2_node"].close()


def test_clock_is_the_wall_clock_without_a_clock_publisher(ros_domain: int, ros_processes: Any) -> None:
    _stub(ros_processes, "silent")
    kwargs = make_ros2_backends(extensions=False, deadlines=FAST)
    try:
        assert not kwargs["clock"].use_sim_time and kwargs["clock"].now() < 100.0
    finally:
        kwargs["ros2_node"].close()


def _pose() -> Any:
    from frida_bt.types import Pose

    return Pose((0.4, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0))
