"""frida's pick under a host tree: the host's tick never waits on compute, an e-stop halts the pick at once,
and compute in the worker leaves runs deterministic across processes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from frida_bt.backends import sim_available
from frida_bt.backends.jobs import COMPUTE
from frida_bt.bench.embed import host_pick
from frida_bt.runtime import run
from frida_bt.testing.goldens import trace_text
from frida_bt.trace import Trace

pytestmark = [pytest.mark.sim, pytest.mark.slow,
              pytest.mark.skipif(not sim_available(), reason="the sim backend is not there")]

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
HOST_TICK_MS = 50.0
"""The longest a 50 Hz host may wait for one tick (and its world step)."""


def test_a_host_ticking_at_50_hz_never_waits_on_a_whole_pick() -> None:
    result = host_pick(seed=1)
    world = result.backends.world
    try:
        assert result.status == "SUCCESS", result.pick.last_failure()
        assert world.oracle()["lifted"]
    finally:
        world.close()
    # The host ticked on while planning, grasp search and perception ran in the worker ...
    assert sum(t.computing for t in result.ticks) >= 20
    # ... and no tick waited on them.  A tick's own time is its wall time less the host thread's
    # wait in the OS run queue (other processes on a shared machine), which no design of ours removes;
    # GIL waits behind the worker are counted.  Measured: at most ~6 ms at load 5 on 2 cores.
    own = [t.loop_ms - t.queued_ms for t in result.ticks]
    assert max(own) < HOST_TICK_MS, sorted(own)[-5:]


@pytest.mark.parametrize("moment", ["any tick", "mid-compute"])
def test_an_estop_at_a_random_moment_halts_the_pick_within_one_host_tick(moment: str) -> None:
    rng = np.random.default_rng(15)
    if moment == "any tick":  # over the whole pick (about 800 host ticks)
        result = host_pick(seed=1, estop_at=int(rng.integers(5, 600)))
    else:  # while a plan or the grasp search is running in the worker
        result = host_pick(seed=1, estop_in_compute=int(rng.integers(1, 20)))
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
