"""SimWorld's clock, frames and bookkeeping."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.sim.world import CONTROL_PERIOD, PHYSICS_HZ, SimConfig, SimWorld

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def world():
    w = SimWorld(SimConfig(scene="default", seed=0, camera_width=32, camera_height=24))
    yield w
    w.close()


def test_step_advances_whole_physics_steps_and_reports_them(world) -> None:
    start = world.now
    assert world.control_period == CONTROL_PERIOD == pytest.approx(5 / PHYSICS_HZ)
    assert world.step(world.control_period) == pytest.approx(5 / PHYSICS_HZ)
    assert world.step(0.0) == pytest.approx(1 / PHYSICS_HZ)  # at least one step
    assert world.step(0.1) == pytest.approx(24 / PHYSICS_HZ)
    assert world.now - start == pytest.approx(30 / PHYSICS_HZ)


def test_named_frames_are_consistent(world) -> None:
    assert world.frame_pose("link_base").position == (0.0, 0.0, 0.0)
    eef = world.frame_pose("link_eef").matrix()
    assert np.allclose(world.frame_pose("xarm_gripper_base_link").matrix(), eef)
    tcp = world.frame_pose("gripper_grasp_frame").matrix()
    assert np.allclose(tcp, world.tcp_pose().matrix())
    assert world.frame_pose("camera_optical").frame == "link_base"


def test_furniture_and_objects_are_named_and_clear_of_the_arm(world) -> None:
    names = world.body_names()
    assert names[world.table.body_id] == "table" and world.robot.body not in names
    assert set(world.objects) <= set(names.values())
    # The table must not reach the arm base: its near edge is in front of the base link.
    base_min_y = world.p.getAABB(world.robot.body, 0, physicsClientId=world.client)[0][1]
    assert world.table.centre[1] + world.table.size[1] / 2 < base_min_y
    assert world.shelf is None


def test_attach_with_weld_carries_the_object_and_detach_releases_it(world) -> None:
    world.arm.reset()
    world.step(0.1)
    name = "cup"
    world.attach(name, weld=True)
    assert name in world.attached
    relative = np.linalg.inv(world.frame_pose("link_eef").matrix()) @ world.objects[name].pose().matrix()
    start = np.array(world.objects[name].pose().position)
    world.arm.set_joint_velocities([0.0, -0.3, 0.0, 0.0, 0.0, 0.0])  # lean back: the cup rises
    world.step(1.0)
    world.arm.stop()
    moved = np.linalg.inv(world.frame_pose("link_eef").matrix()) @ world.objects[name].pose().matrix()
    assert np.abs(moved[:3, 3] - relative[:3, 3]).max() < 0.01
    assert world.objects[name].pose().position[2] > start[2] + 0.05
    world.detach(name)
    world.step(1.0)
    assert name not in world.attached
    assert world.objects[name].bottom_z() == pytest.approx(world.table.top_z, abs=0.01)  # it fell back down


def test_an_object_pushed_off_the_table_lands_on_the_floor_and_is_reported() -> None:
    spec = {"name": "edge", "objects": [{"kind": "can", "x": 0.0, "y": -0.45, "yaw": 0.0}]}
    with SimWorld(SimConfig(scene=spec, seed=0, camera_width=32, camera_height=24)) as w:
        can = w.objects["can"]
        w.p.resetBasePositionAndOrientation(can.body_id, (0.75, -0.45, 0.2), (0, 0, 0, 1), physicsClientId=w.client)
        w.step(1.5)
        assert w.oracle("can")["fell_off"] == ["can"]
        assert can.bottom_z() == pytest.approx(w.table.top_z - 0.73, abs=0.01)  # resting on the floor


class HostTimes:
    """The wall and thread-CPU clocks a held step reads, moved by the test instead of by time."""

    def __init__(self) -> None:
        self.wall = self.cpu = 0.0

    def perf_counter(self) -> float:
        return self.wall

    def thread_time(self) -> float:
        return self.cpu

    def host(self, busy: float, idle: float = 0.0) -> None:
        """The host ran ``busy`` seconds on a CPU and spent ``idle`` off one (asleep, queued)."""
        self.wall += busy + idle
        self.cpu += busy


def test_a_held_step_leaves_the_worker_four_times_the_hosts_cpu_time(world, monkeypatch) -> None:
    # A host that ticks and steps in a tight loop must let the worker run (a spinning host held the
    # GIL and slowed a grasp search several-fold); one that sleeps to its rate has already let it.
    import threading

    from frida_bt.backends.base import JobStatus
    from frida_bt.backends.jobs import COMPUTE, ComputeJob, ComputeWorker
    from frida_bt.backends.sim import world as world_module

    times, waits, release = HostTimes(), [], threading.Event()
    monkeypatch.setattr(world_module, "time", times)
    monkeypatch.setattr(COMPUTE, "wait", lambda timeout=None: waits.append(timeout) or True)
    job = ComputeJob("slow", lambda: release.wait(10.0) and 7)
    start, dt = world.now, world.control_period
    try:
        assert job.poll() is JobStatus.RUNNING and COMPUTE.busy()
        assert world.step(dt) == 0.0  # held: no physics, no sim time
        for busy, idle, wait in [(0.001, 0.0, 0.004),  # a tight loop: 1 ms of tick, then 4 ms for the worker
                                 (0.001, 0.019, 0.0),  # a 50 Hz host that slept 19 ms: no wait
                                 (0.004, 0.006, 0.010),  # 4 ms of CPU and 6 off one: 10 ms more
                                 (0.010, 0.0, dt)]:  # at most one control period
            times.host(busy, idle)
            assert world.step(dt) == 0.0 and world.now == start
            assert waits[-1] == pytest.approx(wait)
    except BaseException:
        job.cancel()  # a job left open would hold physics for every later test in this process
        raise
    finally:
        release.set()
        ComputeWorker.wait(COMPUTE)
    assert not COMPUTE.busy() and COMPUTE.holding()  # returned, outcome unseen: physics still held
    assert world.step(dt) == 0.0 and world.now == start
    assert job.poll() is JobStatus.SUCCEEDED and job.result() == 7 and not COMPUTE.holding()
    assert world.step(dt) == pytest.approx(5 / PHYSICS_HZ)
