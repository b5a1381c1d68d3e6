"""The packaged trees run unchanged with ``--backend ros2`` against ``serve sim``, judged by the served oracle.

Each test is ``frida-bt bench TREE --backend ros2``: the bench starts serve sim as its own child on a
loopback domain of its own, runs the tree through the ros2 backend (a second process, over real DDS)
and reads serve sim's ground truth after every run.  The pick is covered by test_serve_e2e.py's
three-process tests, place by its PICK then PLACE.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.sim]

TREES = Path(__file__).resolve().parents[2] / "trees"
BENCH_S = 600.0
"""A bench's hard limit on a loaded 2-core machine, seconds."""


def _bench(ros_processes, tmp_path: Path, tree: str, *args: str) -> dict:
    out = tmp_path / "bench.json"
    child = ros_processes.frida_bt("bench", str(TREES / tree), *args, "--backend", "ros2", "--json", str(out),
                                   name=f"bench_{Path(tree).stem}", timeout=BENCH_S)
    assert child.wait(BENCH_S) == 0, child.describe()
    return json.loads(out.read_text())


def test_go_to_hand_over_ros2_stands_off_without_touching_anything(ros_processes, tmp_path: Path) -> None:
    bench = _bench(ros_processes, tmp_path, "go_to_hand.yaml", "point=[0.1,-0.5,0.35]", "offset=0.1", "--scenes", "1")
    assert bench["backend"] == "ros2" and bench["successes"] == 1, bench
    assert bench["oracle"]["arm_collisions_none"] == 1.0 and bench["oracle"]["clean"] == 1.0, bench["oracle"]


@pytest.mark.slow
def test_pour_over_ros2_pours_into_the_bowl(ros_processes, tmp_path: Path) -> None:
    bench = _bench(ros_processes, tmp_path, "pour.yaml", "object=cup", "--scene", "pour", "--scenes", "1")
    assert bench["successes"] == 1, bench
    oracle = bench["oracle"]
    assert oracle["pour_ratio"] >= 0.8 and oracle["spilled"] <= 0.1 * oracle["particles"], oracle
