"""A hundred cancels at seeded random moments of motion on the sim: each stops the arm within one tick.

``bench cancel`` does the runs; these check its verdicts (``-m slow``: one sim run, then a hundred).
The after-cancel policy (hold or safe pose) is tested in test_cancel_policy.py.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

from frida_bt.backends import sim_available
from frida_bt.bench import cancel

pytestmark = [pytest.mark.sim, pytest.mark.slow,
              pytest.mark.skipif(not sim_available(), reason="needs the sim backend")]

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"


def _bench(runs: int) -> dict:
    return cancel.run(argparse.Namespace(runs=runs, seed=0, latest=12.0, tree=PICK, params=["object=bottle"]))


def test_one_canceled_run_stops_the_arm_where_it_was() -> None:
    stop = cancel.one(PICK, {"object": "bottle"}, 2, np.random.default_rng([0, 0]), 3.0)
    assert stop is not None and stop["status"] == "CANCELED"
    assert stop["speed"] > cancel.MOVING_RAD_S  # it fired while the arm moved
    assert stop["stop_ms"] <= cancel.TICK_S * 1000 and stop["overshoot_mrad"] < 10.0
    assert stop["drift"] < 1e-3  # rad in the 0.5 s after it settled: it holds there


def test_a_hundred_random_cancels_in_motion_each_stop_the_arm_within_one_tick() -> None:
    out = _bench(100)
    fired = out["canceled_in_motion"]
    assert fired >= 80 and fired + out["ended_first"] == 100  # most moments fall inside the pick's motion
    assert out["all_canceled"] and out["within_one_tick"] == fired
    assert out["stop_ms"]["max"] <= cancel.TICK_S * 1000
    assert out["hold_drift_rad_max"] < 1e-3
