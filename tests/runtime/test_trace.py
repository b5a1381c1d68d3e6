"""Traces: one record per tick from a visitor, deterministic without timings, rendered back."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from frida_bt.clock import SimClock
from frida_bt.runtime import run
from frida_bt.timeline import LEGEND
from frida_bt.trace import Trace, read_trace, render_timeline, summarize


def _trace(make_tree: Any, motion_cls: Any, *moves: dict[str, Any]) -> list[dict[str, Any]]:
    trace = Trace(timings=False)
    run(make_tree(*moves), backends={"motion": motion_cls(), "clock": SimClock()}, trace=trace)
    return trace.records


def test_records_status_changes_writes_and_calls(make_tree: Any, motion: Any) -> None:
    trace = Trace(timings=False)
    run(make_tree({"ticks": 2}, {"fail": "NO_GRASP"}), backends={"motion": motion, "clock": SimClock()}, trace=trace)
    start, t1, t2, end = trace.records
    assert start["kind"] == "start" and [n["path"] for n in start["nodes"]] == ["task", "task/move", "task/move_2"]
    assert t1 == {"kind": "tick", "tick": 1, "t": 0.0,
                  "status": {"task/move": "RUNNING", "task": "RUNNING"},
                  "feedback": {"task/move": "move_2: running"},
                  "calls": [{"backend": "motion", "method": "move_joints", "args": "2, None", "outcome": "job",
                             "node": "task/move"}]}
    assert t2["t"] == 0.02
    assert t2["status"] == {"task/move": "SUCCESS", "task/move_2": "FAILURE", "task": "FAILURE"}
    assert t2["bb"][0] == {"key": "count", "value": "2"}
    assert t2["bb"][1]["key"] == "last_failure" and "NO_GRASP" in t2["bb"][1]["value"]
    assert t2["calls"] == [{"backend": "motion", "method": "move_joints", "outcome": "SUCCEEDED", "node": "task/move"}]
    assert end["kind"] == "end" and end["status"] == "FAILURE" and end["failure"]["node"] == "task/move_2"
    # the runtime stops the arm outside any tick: no node made that call
    assert end["calls"] == [{"backend": "motion", "method": "stop", "args": "", "outcome": "None"}]
    assert "wall_time_s" not in end


def test_same_run_same_trace(make_tree: Any, motion: Any) -> None:
    first = _trace(make_tree, type(motion), {"ticks": 3}, {"ticks": 2})
    second = _trace(make_tree, type(motion), {"ticks": 3}, {"ticks": 2})
    assert first == second
    assert len([r for r in first if r["kind"] == "tick"]) == 4  # move: R R S, move_2 starts on tick 3: R S


def test_cancel_records_stopped_nodes(make_tree: Any, motion: Any) -> None:
    trace = Trace(timings=False)
    run(make_tree({"ticks": 50}), backends={"motion": motion, "clock": SimClock()}, trace=trace,
        cancel=lambda: len(trace.records) > 2)
    end = trace.records[-1]
    assert end["status_changes"] == {"task": "INVALID", "task/move": "INVALID"}
    # cancelled by the run's stop, outside a tick: still the job of the node that started it
    assert end["calls"][0] == {"backend": "motion", "method": "move_joints", "outcome": "CANCELED", "node": "task/move"}


def test_jsonl_file_and_timeline(make_tree: Any, motion: Any, tmp_path: Path) -> None:
    path = tmp_path / "run.jsonl"
    run(make_tree({"ticks": 2}, {"ticks": 1}), backends={"motion": motion, "clock": SimClock()}, trace=path)
    records = read_trace(path)
    assert [json.loads(line)["kind"] for line in path.read_text().splitlines()] == ["start", "tick", "tick", "end"]
    assert "ms" in records[1]["calls"][0]  # file traces keep wall timings
    text = render_timeline(records)
    assert text.splitlines() == [
        "task: SUCCESS after 2 ticks, 0.02 s sim",
        LEGEND,
        "task      R@1 S@2",
        "  move    R@1 S@2",
        "  move_2  S@2",  # done on its first poll: never RUNNING
    ]
    detailed = render_timeline(records, ticks=True)
    assert "   call     motion.move_joints(2, None) -> job" in detailed


def test_summaries_are_short_and_stable() -> None:
    assert summarize(0.1234567) == "0.1235"
    assert summarize((1, 2, 3, 4, 5)) == "(1, 2, 3, …5 items)"
    assert len(summarize("x" * 500)) == 120


def test_timeline_folds_subtrees_that_never_ticked() -> None:
    nodes = [{"path": p} for p in ("t", "t/a", "t/b", "t/b/c", "t/b/c/d", "t/e")]
    records = [{"kind": "start", "tree": "t", "nodes": nodes},
               {"kind": "tick", "tick": 1, "t": 0.0, "status": {"t": "SUCCESS", "t/a": "SUCCESS", "t/e": "SUCCESS"}},
               {"kind": "end", "status": "SUCCESS", "ticks": 1, "sim_time_s": 0.0}]
    assert render_timeline(records).splitlines()[2:] == [  # labels padded to the deepest ("      d") + 2
        "t        S@1",
        "  a      S@1",
        "  b      (never ticked, nor the 2 nodes below)",
        "  e      S@1",
    ]
    assert render_timeline(records, every_node=True).splitlines()[4:7] == [
        "  b      (never ticked)", "    c    (never ticked)", "      d  (never ticked)"]
