"""run() on the real simulation: ground-truth outcome, determinism, and a safe stop on cancel."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from frida_bt.backends import make_backends, sim_available
from frida_bt.runtime import run
from frida_bt.testing.goldens import trace_text
from frida_bt.trace import Trace
from frida_bt.types import FailureKind

pytestmark = [pytest.mark.sim, pytest.mark.skipif(not sim_available(), reason="the sim backend is not there yet")]

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"


def test_pick_on_sim_lifts_the_bottle_and_repeats_exactly() -> None:
    traces, results = [], []
    for _ in range(2):
        trace = Trace(timings=False)
        results.append(run(PICK, {"object": "bottle"}, backends="sim", seed=1, trace=trace))
        traces.append(trace_text(trace.records))
    first = results[0]
    assert first.status == "SUCCESS", first.failure
    assert first.oracle is not None and first.oracle["lifted"] and first.oracle["held"]  # ground truth, not belief
    assert first.outputs["pick_result"].object_name == "bottle"
    assert first.ticks > 50
    assert 0.015 < first.sim_time_s / (first.ticks - 1) < 0.025  # one ~20 ms control period of physics per tick
    assert first.phases["world.step"] > 0 and first.phases["generate_grasps"] > 0
    assert traces[0] == traces[1]  # same seed, tree and params: the same trace
    assert results[1].ticks == first.ticks


def test_cancel_mid_motion_stops_the_arm() -> None:
    backends = make_backends("sim", seed=2)
    motion, world = backends.motion, backends.world
    moving = {"seen": False}

    def cancel() -> bool:
        # Cancel while the arm is on its way to table_stare, 0.3 s after the first tick.
        moving["seen"] = moving["seen"] or world.now > 0.3
        return moving["seen"]

    result = run(PICK, {"object": "bottle"}, backends=backends, cancel=cancel)
    assert result.failure is not None and result.failure.kind is FailureKind.CANCELED
    stopped = np.array(motion.joints())
    world.step(0.5)
    assert np.abs(np.array(motion.joints()) - stopped).max() < 0.01  # rad: the arm holds where it stopped
