"""The guarded descent's contact detector on synthetic effort residuals (50 Hz samples)."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.motion.guarded_descent import ContactDetector, DescentConfig

pytestmark = pytest.mark.sim

DT = 0.02


def _feed(detector: ContactDetector, residuals, ratios=None) -> float | None:
    """Feed samples; return the time of the first trip, or None."""
    for k, r in enumerate(residuals):
        ratio = 1.0 if ratios is None else ratios[k]
        if detector.update(k * DT, np.asarray(r, dtype=float), ratio):
            return k * DT
    return None


def test_a_sustained_jump_on_a_watched_joint_trips_after_three_samples() -> None:
    r = np.zeros((100, 6))
    r[60:, 2] = 2.0  # J3 loaded by contact at t = 1.2 s
    d = ContactDetector(DescentConfig())
    assert _feed(d, r) == pytest.approx(1.2 + 2 * DT)
    assert d.reason == "effort jump"


def test_slow_drift_and_unwatched_joints_do_not_trip() -> None:
    t = np.arange(200) * DT
    r = np.zeros((200, 6))
    r[:, 1] = 0.8 * t  # 3.2 N m of slow posture drift over 4 s: FRIDA's absolute test tripped on this
    r[:, 0] = r[:, 5] = 10.0 * np.sin(t)  # J1 / J6 wander: never watched
    d = ContactDetector(DescentConfig())
    assert _feed(d, r) is None


def test_a_stall_counts_as_contact() -> None:
    ratios = [1.0] * 50 + [0.1] * 50
    d = ContactDetector(DescentConfig())
    tripped = _feed(d, np.zeros((100, 6)), ratios)
    assert tripped == pytest.approx(1.0 + 0.25, abs=DT)
    assert d.reason == "stalled"


def test_nothing_is_judged_while_the_descent_starts() -> None:
    r = np.zeros((100, 6))
    r[1:10, 2] = 5.0  # start-up transient inside settle_time (0.3 s), after the sample at rest
    d = ContactDetector(DescentConfig())
    assert _feed(d, r) is None


def test_a_contact_made_while_the_baseline_forms_trips_against_the_residual_at_rest() -> None:
    r = np.zeros((100, 6))
    r[5:, 1] = 5.0  # the held object touches at 0.1 s: the 0.3-0.5 s baseline is loaded already
    d = ContactDetector(DescentConfig())
    assert _feed(d, r) == pytest.approx(0.3)
    assert d.reason == "effort above rest"
