"""bench soak: many runs in one process, and what grows (here on the fakes: nothing that leaks)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from frida_bt.bench import soak
from frida_bt.errors import UsageError

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"


def test_a_soak_on_the_fakes_leaves_no_keys_clients_fds_or_threads_behind() -> None:
    out = soak.run(argparse.Namespace(runs=20, backend="fake", tree=PICK, params=["object=bottle"]))
    assert out["runs"] == 20 and out["ok"] == 20
    for grown in ("fds", "threads", "pybullet_clients", "blackboard_keys", "blackboard_clients"):
        first, last = out[grown]
        assert last == first, grown
    assert out["rss_mb"][0] > 0


def test_a_soak_needs_two_runs() -> None:
    with pytest.raises(UsageError, match="at least 2 runs"):
        soak.run(argparse.Namespace(runs=1, backend="fake", tree=PICK, params=["object=bottle"]))
