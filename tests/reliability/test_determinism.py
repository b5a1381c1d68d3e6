"""Two processes running the same tree, seed and params on the sim write the same normalised trace."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from frida_bt.backends import sim_available

pytestmark = [pytest.mark.sim, pytest.mark.slow,
              pytest.mark.skipif(not sim_available(), reason="needs the sim backend")]

TREES = Path(__file__).resolve().parents[2] / "trees"
WALL = ("ms", "wall_time_s", "phases")
"""Wall-clock fields: the only ones that may differ between two runs."""


def normalised_hash(trace: Path) -> str:
    """sha256 of the trace's records without their wall-clock fields."""
    def strip(value):  # noqa: ANN001, ANN202
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if k not in WALL}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value
    records = [strip(json.loads(line)) for line in trace.read_text().splitlines()]
    return hashlib.sha256(json.dumps(records, sort_keys=True).encode()).hexdigest()


@pytest.mark.parametrize(("tree", "params"), [("pick.yaml", ["object=bottle"]),
                                              ("manipulation.yaml", ["task_type=pick_and_place", "object=bottle"])])
def test_two_processes_at_once_write_the_same_trace(tree: str, params: list[str], tmp_path: Path) -> None:
    exe = Path(sys.executable).with_name("frida-bt")
    traces = [tmp_path / f"{i}.jsonl" for i in range(2)]
    procs = [subprocess.Popen([str(exe), "run", str(TREES / tree), *params, "--seed", "1", "-q", "--trace", str(t)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for t in traces]
    for p in procs:  # both at once: each runs while the other loads the CPU
        _, err = p.communicate(timeout=1800)
        assert p.returncode in (0, 1), err
    assert normalised_hash(traces[0]) == normalised_hash(traces[1])
