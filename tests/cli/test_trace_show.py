"""`frida-bt trace show`: per-tick runs folded into spans, a legend, and `--failed`'s chain with its evidence."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from frida_bt.cli import main
from frida_bt.timeline import LEGEND, fold_marks, read_trace

SMALL = Path(__file__).with_name("small.yaml")
"""A guard over a slow move, then a detection retried twice (also the live view's test tree)."""

# the move lasts 0.1 s (five 20 ms ticks), every detection misses
SCRIPT = "move_joints=ok~0.1;detect=miss"


@pytest.fixture
def small_trace(tmp_path: Path) -> Path:
    trace = tmp_path / "small.jsonl"
    code = main(["run", str(SMALL), "--backend", "fake", "--inject", SCRIPT, "-q",
                 "--trace", str(trace)])
    assert code == 1
    return trace


def _show(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    assert main(["trace", "show", *args]) == 0
    return capsys.readouterr().out


def test_timeline_folds_every_tick_runs_into_spans(small_trace: Path, capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert _show(capsys, str(small_trace)).splitlines() == [
        "small: FAILURE after 7 ticks, 0.12 s sim",
        "failure: PERCEPTION/OBJECT_NOT_FOUND at small/find/detect: fake detect: scripted miss",
        LEGEND,
        "small          R@1 F@7",
        "  watched      R@1 S@6",
        "    is_bottle  S@1..6",  # the guard's `when` succeeded on each of ticks 1 to 6
        "    to_stare   R@1 S@6",
        "  find         R@6 F@7",
        "    detect     F@6..7",
    ]


def test_failed_shows_the_chain_and_its_evidence(small_trace: Path, capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert _show(capsys, str(small_trace), "--failed").splitlines() == [
        "small: FAILURE after 7 ticks, 0.12 s sim",
        "failure: PERCEPTION/OBJECT_NOT_FOUND at small/find/detect: fake detect: scripted miss",
        "failure chain, root first (type, the tick it last failed, its last feedback):",
        "  small       Sequence         F@7",
        "    find      Retry            F@7  'final failure [status: 2 failure from 2]'",
        "      detect  Detect           F@7 (failed 2 times)  'OBJECT_NOT_FOUND: fake detect: scripted miss'",
        "evidence at small/find/detect (tick 7):",
        "  feedback OBJECT_NOT_FOUND: fake detect: scripted miss",
        "  write    last_failure = Failure(kind=PERCEPTION, code='OBJECT_NOT_FOUND', "
        "message='fake detect: scripted miss', node='small/find/detect')  [tick 7]",
        "  call     perception.detect('bottle') -> job  [tick 7]",
        "  call     perception.detect -> FAILED OBJECT_NOT_FOUND  [tick 7]",
    ]


def test_failed_lists_the_recoveries_that_failed_too(trees_dir: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    trace = tmp_path / "pick.jsonl"
    assert main(["run", str(trees_dir / "pick.yaml"), "object=bottle", "--backend", "fake", "--inject", "detect=miss",
                 "-q", "--trace", str(trace)]) == 1
    capsys.readouterr()
    lines = _show(capsys, str(trace), "--failed").splitlines()
    chain = [line.split()[0] for line in lines[3:lines.index(next(x for x in lines if x.startswith("evidence")))]]
    assert chain == ["pick", "pick_or_recover", "cutlery_or_gpd", "gpd_pick", "looks", "first_look", "find_object",
                     "detect_and_cluster", "detect", "+", "+"]
    assert any(line.strip().startswith("+ re_perceive") and line.endswith("(also failed)") for line in lines)
    assert any(line.strip().startswith("+ on_failure") and "'success is failure'" in line for line in lines)
    assert lines[-1] == "  call     perception.detect -> FAILED OBJECT_NOT_FOUND  [tick 3]"


def test_failed_on_a_run_that_succeeded(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    trace = tmp_path / "ok.jsonl"
    assert main(["run", str(SMALL), "--backend", "fake", "--inject", "detect=miss,ok", "-q",
                 "--trace", str(trace)]) == 0
    capsys.readouterr()
    assert _show(capsys, str(trace), "--failed").splitlines() == [
        "small: SUCCESS after 2 ticks, 0.02 s sim",
        "no failure chain: the run ended SUCCESS (1 leaves failed on the way and were recovered)",
    ]


def test_a_trace_without_call_owners_lists_the_calls_of_the_failing_ticks(small_trace: Path, tmp_path: Path,
                                                                          capsys: pytest.CaptureFixture[str]) -> None:
    # traces written before calls named their node
    records = read_trace(small_trace)
    for rec in records:
        for call in rec.get("calls", []):
            call.pop("node", None)
    old = tmp_path / "old.jsonl"
    old.write_text("".join(json.dumps(rec) + "\n" for rec in records))
    capsys.readouterr()
    text = _show(capsys, str(old), "--failed")
    assert "  call     perception.detect -> FAILED OBJECT_NOT_FOUND  [tick 7]" in text
    assert "every call of those ticks is listed" in text


def test_failed_after_a_timeout_shows_the_leaf_the_safe_stop_failed(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # the limit falls during the move to the stare pose, a safe-stop step that runs on; the next leaf
    # (detect) is failed by the run's safe stop
    trace = tmp_path / "late.jsonl"
    assert main(["run", str(SMALL), "--backend", "fake", "--inject", SCRIPT, "-q",
                 "--max-sim-time", "0.05", "--trace", str(trace)]) == 1
    capsys.readouterr()
    lines = _show(capsys, str(trace), "--failed").splitlines()
    assert lines[1] == "failure: TIMEOUT/TIMEOUT at small: no result within 0.05 s"
    assert lines[3] == "  small  Sequence         F@7"
    assert lines[4] == "evidence at small/find/detect (tick 7):"
    assert lines[5] == "  feedback TIMEOUT: no result within 0.05 s: the run's safe stop"


def test_fold_marks() -> None:
    assert fold_marks([("S", 1), ("S", 2), ("S", 3), ("F", 4), ("S", 5), ("S", 7), ("S", 8)]) == [
        "S@1..3", "F@4", "S@5", "S@7..8"]
    assert fold_marks([("R", 1), ("S", 2), ("R", 3), ("S", 4)]) == ["R@1", "S@2", "R@3", "S@4"]
    assert fold_marks([]) == []


def test_failed_at_a_decorator_shows_the_leaves_that_failed_under_it(trees_dir: Path, tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # every pre-grasp motion fails to plan: the run reports the first failure nothing recovered from (the
    # frontal pre-grasp), and the chain shows the try_each that passed it on
    trace = tmp_path / "exhausted.jsonl"
    assert main(["run", str(trees_dir / "pick.yaml"), "object=bottle", "--backend", "fake", "--inject",
                 "move_to_pose=fail:PLAN_FAILED", "-q", "--trace", str(trace)]) == 1
    capsys.readouterr()
    lines = _show(capsys, str(trace), "--failed").splitlines()
    frontal = "pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/first_look/undisturbed/grasp_configs/frontal_first"
    leaf = f"{frontal}/frontal_grasps/grasps/grasp_attempt/grasp/pre_grasp"
    assert lines[1] == f"failure: PLANNING/PLAN_FAILED at {leaf}: fake move_to_pose: scripted PLAN_FAILED"
    assert any(line.split()[:3] == ["grasps", "TryEach", "F@5"] for line in lines)
    evidence = [line for line in lines if line.startswith("evidence")]
    # the leaf whose failure the try_each passed on; not the branch choices under it that answered "no"
    assert evidence == [f"evidence at {leaf} (tick 5):"]
    assert lines[-1] == "  call     motion.move_to_pose -> FAILED PLAN_FAILED  [tick 5]"
