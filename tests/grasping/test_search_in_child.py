"""A grasp search asked for in the compute worker runs in the compute child, with the same grasps and draws."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.child_process import CHILD
from frida_bt.backends.grasping.gpd import SEARCH_TARGET, GpdGrasping
from frida_bt.backends.jobs import ComputeJob, poll_settled
from frida_bt.types import Cluster

pytestmark = pytest.mark.sim  # open3d normals


def _generator() -> GpdGrasping:
    return GpdGrasping(rng=np.random.default_rng(7), time_budget_s=60.0)  # a budget no search here hits


@pytest.mark.parametrize("config", ["top", "frontal"])
def test_a_search_in_the_worker_is_the_search_in_this_process(can_cluster: Cluster, config: str) -> None:
    here, there = _generator(), _generator()
    local = here.search(can_cluster, here.config(config))
    calls = CHILD.calls[SEARCH_TARGET]
    job = ComputeJob("grasps", lambda: there.search(can_cluster, there.config(config)))
    poll_settled(job)
    remote = job.result()
    assert CHILD.calls[SEARCH_TARGET] == calls + 1  # it ran in the child
    assert len(local.score) > 10
    for name in ("rotation", "position", "width", "score"):
        assert np.array_equal(getattr(local, name), getattr(remote, name)), name
    assert local.terms.keys() == remote.terms.keys()
    assert all(np.array_equal(local.terms[k], remote.terms[k]) for k in local.terms)
    assert {k: v for k, v in local.stats.items() if k != "search_ms"} == \
        {k: v for k, v in remote.stats.items() if k != "search_ms"}
    # the generator's state came back: the next draws, and so the next search, are the same
    assert here._rng.bit_generator.state == there._rng.bit_generator.state


def test_a_failing_search_in_the_child_raises_in_the_worker(can_cluster: Cluster) -> None:
    gen = _generator()
    job = ComputeJob("grasps", lambda: gen.search(can_cluster, "not a config"))
    with pytest.raises(RuntimeError, match="search_in_child"):
        poll_settled(job)
