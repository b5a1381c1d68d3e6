"""serve sim's physics thread: Tasks start and poll there, a cancel stops the arm, faults fail the Task."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.constants import NAMED_POSES
from frida_bt.types import Code, MotionOptions, Point

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def served() -> Iterator[object]:
    pytest.importorskip("pybullet")
    from frida_bt.backends.sim.bundle import make_sim_backends
    from frida_bt.serve.servant import SimServant
    from frida_bt.serve.simloop import SimLoop

    steps: list[float] = []
    loop = SimLoop(lambda: make_sim_backends(seed=1), on_step=lambda info: steps.append(info.now))
    loop.start()
    servant = SimServant(loop)
    servant.steps = steps  # type: ignore[attr-defined]
    yield servant
    loop.stop()


def test_a_motion_task_moves_the_arm_on_the_sim_clock(served) -> None:
    task = served.move_joints(NAMED_POSES["nav_pose"], MotionOptions())
    assert task.wait(120) and task.status is JobStatus.SUCCEEDED, task.failure
    joints = served.loop.call("joints", lambda: served.loop.world.arm.joints()).value
    assert np.allclose(joints, NAMED_POSES["nav_pose"], atol=0.02)
    assert served.steps and served.steps == sorted(served.steps)  # /clock only moves forward


def test_a_cancel_mid_motion_stops_the_arm(served) -> None:
    world = served.loop.world
    assert served.move_joints(NAMED_POSES["nav_pose"], MotionOptions()).wait(120)  # away from the goal, in any test order
    start = served.loop.call("q", lambda: world.arm.joints()).value
    task = served.move_joints(NAMED_POSES["table_stare"], MotionOptions(velocity=0.05))
    moved, canceled = threading.Event(), threading.Event()
    # the sim thread holds once the arm has moved until this thread has canceled: unpaced physics
    # would otherwise finish the slow motion before a busy machine schedules the cancel (CI did)
    served.loop.submit("wait", lambda: _until_moved(world, start, moved, canceled))
    assert moved.wait(60)
    task.cancel()
    canceled.set()
    assert task.wait(30) and task.status is JobStatus.CANCELED
    assert task.failure.code == Code.CANCELED
    a = served.loop.call("q", lambda: world.arm.joints()).value
    served.loop.call("hold", lambda: _steps(world, 60)).value  # 60 control periods (1.25 s) of physics later
    b = served.loop.call("q", lambda: world.arm.joints()).value
    assert np.abs(np.subtract(a, b)).max() < 2e-3
    assert np.abs(np.subtract(b, NAMED_POSES["table_stare"])).max() > 0.05  # stopped short of the goal


def test_a_fault_in_a_request_fails_that_task_and_the_loop_serves_on(served) -> None:
    bad = served.loop.call("bad", lambda: 1 / 0)
    assert bad.status is JobStatus.FAILED and bad.failure.code == Code.BACKEND_ERROR
    assert "ZeroDivisionError" in bad.failure.message
    assert served.oracle().wait(30)


def test_pick_perception_takes_the_label_of_the_detection_near_its_point(served) -> None:
    served.move_joints(NAMED_POSES["table_stare"], MotionOptions()).wait(120)
    found = served.detect("bottle")
    assert found.wait(30) and found.ok, found.failure
    point = found.value.point
    cluster = served.pick_cloud(Point(point.xyz))
    assert cluster.wait(30) and cluster.ok, cluster.failure
    assert cluster.value.label == "bottle"
    # its primitives went into the planning scene, as FRIDA's perception_3d puts them into MoveIt
    scene = served.loop.call("scene", lambda: list(served.loop.backends.motion.scene.objects)).value
    assert {"table", "bottle"} <= set(scene) and any(i.startswith("other_") for i in scene), scene
    # the grasp request with the served cloud gets the full cluster back (plane and surroundings)
    assert served.cluster_for(cluster.value.points.astype(np.float32).astype(float)) is cluster.value
    grasps = served.grasps(cluster.value.points.astype(np.float32).astype(float), "custom_gripper.cfg", 15)
    assert grasps.wait(60) and grasps.ok and len(grasps.value) > 0


def _until_moved(world, start, moved, canceled):
    """A Job polled on the sim thread: once the arm has moved, it holds that thread until ``canceled``."""
    from frida_bt.backends.jobs import StepJob

    def step():
        if np.abs(np.subtract(world.arm.joints(), start)).max() <= 0.02:
            return StepJob.PENDING
        moved.set()
        return canceled.wait(30)
    return StepJob("until_moved", step)


def _steps(world, n):
    from frida_bt.backends.jobs import StepJob

    left = [n]

    def step():
        left[0] -= 1
        return True if left[0] <= 0 else StepJob.PENDING
    return StepJob("steps", step)


def test_between_a_clients_calls_the_world_holds_still(served) -> None:
    world = served.loop.world
    before = served.loop.call("now", lambda: float(world.now)).value
    after = served.loop.call("now", lambda: float(world.now)).value  # the next call, well within CLIENT_GRACE
    assert after == before
    q = served.loop.call("q", lambda: world.arm.joints()).value
    far = max(("nav_pose", "table_stare"), key=lambda n: float(np.abs(np.subtract(NAMED_POSES[n], q)).max()))
    moved = served.move_joints(NAMED_POSES[far], MotionOptions())
    assert moved.wait(120) and moved.ok
    assert served.loop.call("now", lambda: float(world.now)).value > after + 0.5  # a motion is physics time
