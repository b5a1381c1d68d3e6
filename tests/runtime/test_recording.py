"""Recordings: the null recorder costs nothing; the rerun recorder writes an .rrd the SDK reads back."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from frida_bt.clock import SimClock
from frida_bt.recording import NullRecorder, RerunRecorder
from frida_bt.runtime import run


class ListRecorder(NullRecorder):
    def __init__(self) -> None:
        self.events: list[tuple[Any, ...]] = []
        self.now = 0.0

    def set_time(self, sim_time_s: float) -> None:
        self.now = sim_time_s

    def log_status(self, node_path: str, status: str) -> None:
        self.events.append((round(self.now, 6), node_path, status))

    def log_text(self, entity: str, text: str, level: str = "INFO") -> None:
        self.events.append((round(self.now, 6), entity, text))


def test_runtime_logs_tree_status_over_sim_time(make_tree: Any, motion: Any) -> None:
    rec = ListRecorder()
    run(make_tree({"ticks": 2}), backends={"motion": motion, "clock": SimClock()}, record=rec)
    assert rec.events == [
        (0.0, "task/move", "RUNNING"), (0.0, "task", "RUNNING"),
        (0.02, "task/move", "SUCCESS"), (0.02, "task", "SUCCESS"),
        (0.02, "run", "SUCCESS"),
    ]


def test_rerun_recording_file(make_tree: Any, motion: Any, tmp_path: Path) -> None:
    pytest.importorskip("rerun")
    path = tmp_path / "run.rrd"
    recorder = RerunRecorder(path)
    recorder.set_time(0.5)
    recorder.log_points("perception/cloud", np.random.default_rng(0).random((50_000, 3)))
    recorder.log_boxes("perception/boxes", [[0, -0.4, 0.1]], [[0.03, 0.03, 0.1]], labels=["bottle"])
    recorder.log_trajectory("motion/tcp", [[0, -0.3, 0.3], [0, -0.4, 0.2]])
    run(make_tree({"ticks": 3}), backends={"motion": motion, "clock": SimClock()}, record=recorder)
    recorder.close()
    assert path.stat().st_size > 0
    rerun_cli = Path(sys.executable).with_name("rerun")
    if not rerun_cli.exists():
        pytest.skip("the rerun command is not installed beside this Python")
    printed = subprocess.run([str(rerun_cli), "rrd", "print", str(path)], capture_output=True, text=True,
                             timeout=60, check=True).stdout
    for entity in ("/perception/cloud", "/perception/boxes", "/motion/tcp", "/tree/task/move", "/run"):
        assert entity in printed, entity


def test_backends_are_not_handed_the_recorder(make_tree: Any, motion: Any) -> None:
    # What backends compute is logged from the tick thread by frida_bt.scene_recording; a backend that
    # logged itself would do so from its compute worker, where rerun has no sim time.
    motion.recorder = None
    run(make_tree({"ticks": 1}), backends={"motion": motion, "clock": SimClock()}, record=ListRecorder())
    assert motion.recorder is None
