"""End to end in the sim: camera cluster -> generated grasp -> scripted IK pick -> the oracle says held."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.grasping.gpd import GpdGrasping

pytestmark = pytest.mark.sim


def test_top1_grasp_of_a_can_holds_through_lift_and_hold() -> None:
    from frida_bt.bench._grasp_hold import HOLD, HoldTrials
    from frida_bt.constants import NAMED_POSES

    trials = HoldTrials()
    gen = GpdGrasping(rng=np.random.default_rng(0), time_budget_s=2.0,
                      reach=trials.reach(np.asarray(NAMED_POSES["table_stare"]), np.random.default_rng(1)))
    result = trials.trial("can", 0, lambda cluster: gen.compute(cluster, "top", 5))
    assert result.cluster is not None and len(result.cluster.points) > 300
    assert result.grasp is not None and result.grasp.config == "top"
    assert result.grasp.width == pytest.approx(0.066, abs=0.006)  # the can's diameter
    assert result.reason == "held", result.reason
    assert result.held and HOLD == 2.0
