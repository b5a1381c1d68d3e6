"""frida's pick under a host tree: the host's tick never does compute or waits for it, an e-stop halts the
pick at once, and compute in the worker leaves runs deterministic across processes."""

from __future__ import annotations

import concurrent.futures
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
import pytest

from frida_bt.backends import child_process, sim_available
from frida_bt.backends.grasping.gpd import SEARCH_TARGET, GpdGrasping
from frida_bt.backends.jobs import COMPUTE
from frida_bt.backends.motion.ik import IKSolver
from frida_bt.backends.motion import planner
from frida_bt.backends.motion.octomap import OccupancyMap
from frida_bt.backends.perception import flat_grasp, pick
from frida_bt.backends.sim import world as world_module
from frida_bt.backends.sim.detector import SimDetector
from frida_bt.backends.sim.render_process import RENDERER
from frida_bt.bench.embed import host_pick
from frida_bt.runtime import run
from frida_bt.testing.goldens import trace_text
from frida_bt.trace import Trace

pytestmark = [pytest.mark.sim, pytest.mark.slow,
              pytest.mark.skipif(not sim_available(), reason="the sim backend is not there")]

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
STEPS_PER_HOST_TICK = 5
"""Physics steps one host tick may advance: one control period (5 steps of 240 Hz), never a catch-up."""
COMPUTE_CALLS = [(planner, "plan_joint_path"), (IKSolver, "solve"), (GpdGrasping, "compute"), (SimDetector, "detect"),
                 (pick, "pick_cluster"), (GpdGrasping, "search_here"), (flat_grasp, "estimate_flat"),
                 (flat_grasp, "estimate_rim"), (OccupancyMap, "insert")]
"""The heavy calls of planning, IK, grasp search, perception and the occupancy map, whose thread the test records."""


class HostLoopSpy:
    """Records, once the host's first tick has begun, which thread runs each compute call, and every
    wait a leaf's tick makes (``COMPUTE.wait``, ``time.sleep``, a result taken from an unfinished Future)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.ticking = self.began = False
        self.calls: list[tuple[str, str]] = []
        self.waits: list[str] = []
        self.in_process_renders = 0
        for owner, name in COMPUTE_CALLS:
            monkeypatch.setattr(owner, name, self._recorded(getattr(owner, name), name))
        monkeypatch.setattr(world_module, "render_image", self._counted(world_module.render_image))
        monkeypatch.setattr(py_trees.trees.BehaviourTree, "tick", self._tick(py_trees.trees.BehaviourTree.tick))
        monkeypatch.setattr(COMPUTE, "wait", self._waiting(COMPUTE.wait, "COMPUTE.wait"))
        monkeypatch.setattr(time, "sleep", self._waiting(time.sleep, "time.sleep"))
        result = concurrent.futures.Future.result

        def future_result(future: concurrent.futures.Future[Any], timeout: float | None = None) -> Any:
            if self.ticking and not future.done():
                self.waits.append("Future.result")
            return result(future, timeout)

        monkeypatch.setattr(concurrent.futures.Future, "result", future_result)

    def _recorded(self, fn: Callable[..., Any], name: str) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            if self.began:
                self.calls.append((name, threading.current_thread().name))
            return fn(*args, **kwargs)

        return call

    def _counted(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            self.in_process_renders += self.began
            return fn(*args, **kwargs)

        return call

    def _tick(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        def tick(tree: Any, *args: Any, **kwargs: Any) -> Any:
            self.ticking = self.began = True
            try:
                return fn(tree, *args, **kwargs)
            finally:
                self.ticking = False

        return tick

    def _waiting(self, fn: Callable[..., Any], name: str) -> Callable[..., Any]:
        def wait(*args: Any, **kwargs: Any) -> Any:
            if self.ticking and threading.current_thread() is threading.main_thread():
                self.waits.append(name)
            return fn(*args, **kwargs)

        return wait


GRASP_SEARCH_FLOOR_S = 1.0
"""Wall seconds every grasp search takes at least in these tests, so that compute spans host ticks
however fast the machine is (at 50 Hz, about 50 ticks; the tests need 10)."""


def _slowed(compute: Callable[..., Any]) -> Callable[..., Any]:
    def slow(*args: Any, **kwargs: Any) -> Any:
        time.sleep(GRASP_SEARCH_FLOOR_S)  # in the worker, before the search: its own budget is untouched
        return compute(*args, **kwargs)
    return slow


def test_a_host_ticking_at_50_hz_never_waits_on_a_whole_pick(monkeypatch: pytest.MonkeyPatch) -> None:
    spy = HostLoopSpy(monkeypatch)
    monkeypatch.setattr(GpdGrasping, "compute", _slowed(GpdGrasping.compute))
    renders, searches = RENDERER.renders, child_process.CHILD.calls[SEARCH_TARGET]
    result = _lifted(host_pick(seed=1))
    # The host ticked on while planning, grasp search and perception ran in the worker (a compute
    # that blocked the tick would leave one computing tick per Job; a 1 s search spans dozens) ...
    assert sum(t.computing for t in result.ticks) >= 5
    # ... and no tick did their work or waited for them.  Counted, not timed (the wall figures
    # are `frida-bt bench embed`'s): what a tick may do is bounded, whatever the machine's speed.
    _assert_nothing_on_the_tick_thread(spy, result, {"plan_joint_path", "solve", "compute", "detect", "pick_cluster"})
    # pybullet keeps the GIL while it renders: every frame of the pick came from the compute child
    assert RENDERER.renders - renders >= 2
    # the grasp search's numpy and open3d calls ran in the compute child, not in this process's GIL
    assert "search_here" not in {name for name, _ in spy.calls}
    assert child_process.CHILD.calls[SEARCH_TARGET] > searches
    # the objects the imports left are frozen: no collection of the oldest generation in a tick
    assert max(t.gc_generation for t in result.ticks) < 2


def test_a_host_ticking_a_cutlery_pick_renders_no_frame_on_its_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    # flat_grasp averages 10 frames: each is a compute Job of its own, rendered in the compute child
    spy = HostLoopSpy(monkeypatch)
    renders = RENDERER.renders
    result = _lifted(host_pick(seed=0, obj="spoon", scene="cutlery"))
    _assert_nothing_on_the_tick_thread(spy, result, {"estimate_flat", "plan_joint_path"})
    assert RENDERER.renders - renders >= 10


def test_a_host_ticking_a_pick_with_a_scan_renders_no_frame_on_its_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    # scan_environment inserts a camera cloud into the occupancy map at 4 arm poses: compute Jobs
    spy = HostLoopSpy(monkeypatch)
    renders = RENDERER.renders
    result = host_pick(seed=1, scan_environment=True)
    result.backends.world.close()
    assert result.status in ("SUCCESS", "FAILURE")  # it ran to its end; the outcome is the tree's
    _assert_nothing_on_the_tick_thread(spy, result, {"insert", "plan_joint_path"})
    assert sum(name == "insert" for name, _ in spy.calls) >= 4 and RENDERER.renders - renders >= 4


def _lifted(result: Any) -> Any:
    """``result``, a host-ticked pick that succeeded and lifted its object; its world closed."""
    world = result.backends.world
    try:
        assert result.status == "SUCCESS", result.pick.last_failure()
        assert world.oracle()["lifted"]
    finally:
        world.close()
    return result


def _assert_nothing_on_the_tick_thread(spy: HostLoopSpy, result: Any, expected: set[str]) -> None:
    """The compute calls ``expected`` ran, all of them in the worker; no tick waited, rendered or caught up."""
    assert expected <= {name for name, _ in spy.calls}
    assert [(name, thread) for name, thread in spy.calls if not thread.startswith("frida-compute")] == []
    assert spy.waits == [] and spy.in_process_renders == 0
    assert max(t.physics_steps for t in result.ticks) == STEPS_PER_HOST_TICK


@pytest.mark.parametrize("moment", ["any tick", "mid-compute"])
def test_an_estop_at_a_random_moment_halts_the_pick_within_one_host_tick(moment: str,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(15)
    if moment == "any tick":  # over the whole pick (about 800 host ticks)
        result = host_pick(seed=1, estop_at=int(rng.integers(5, 600)))
    else:  # while a compute Job runs in the worker (each grasp search for at least a second)
        monkeypatch.setattr(GpdGrasping, "compute", _slowed(GpdGrasping.compute))
        result = host_pick(seed=1, estop_in_compute=int(rng.integers(1, 10)))
    world, motion = result.backends.world, result.backends.motion
    try:
        estop_at = result.estop_tick
        assert estop_at is not None
        assert result.halted_tick is not None and result.halted_tick - estop_at <= 1, (estop_at, result.halted_tick)
        assert result.pick.status.value == "INVALID"  # stopped by the selector, its Jobs cancelled
        COMPUTE.wait()  # a plan cut off mid-way finishes in the worker; its result is dropped
        stopped = np.array(motion.joints())
        world.step(0.5)
        assert np.abs(np.array(motion.joints()) - stopped).max() < 0.01  # rad: the arm holds where it stopped
    finally:
        world.close()


CHILD = """
import sys
from frida_bt.runtime import run
from frida_bt.testing.goldens import trace_text
from frida_bt.trace import Trace
trace = Trace(timings=False)
run(sys.argv[1], {"object": "bottle"}, backends="sim", seed=1, trace=trace)
sys.stdout.write(trace_text(trace.records))
"""


def test_a_sim_pick_has_the_same_trace_in_another_process() -> None:
    trace = Trace(timings=False)
    result = run(PICK, {"object": "bottle"}, backends="sim", seed=1, trace=trace)
    assert result.status == "SUCCESS", result.failure
    env = {**os.environ, "PYTHONHASHSEED": "7"}  # another hash seed: set and dict order must not matter
    child = subprocess.run([sys.executable, "-c", CHILD, str(PICK)], check=True, env=env, timeout=600,
                           capture_output=True, text=True)
    assert child.stdout == trace_text(trace.records)
