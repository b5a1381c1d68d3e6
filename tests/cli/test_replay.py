"""`frida-bt replay TRACE`: re-run what a trace records and name the first record that differs."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest

from frida_bt.backends import sim_available
from frida_bt.cli import main
from frida_bt.replay import first_difference
from frida_bt.timeline import read_trace

DETECT = "pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/first_look/find_object/detect_and_cluster/detect"


@pytest.fixture
def trees(trees_dir: Path, tmp_path: Path) -> Path:
    """A copy of the project's trees that a test may edit."""
    return Path(shutil.copytree(trees_dir, tmp_path / "trees"))


def _record(tree: Path, trace: Path, *args: str, code: int = 1) -> list[dict[str, Any]]:
    assert main(["run", str(tree), *args, "-q", "--trace", str(trace)]) == code
    return read_trace(trace)


def _write(path: Path, records: list[dict[str, Any]]) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


def test_replay_of_a_failed_run_reproduces_it(trees: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    trace = tmp_path / "gives_up.jsonl"
    records = _record(trees / "pick.yaml", trace, "object=bottle", "--backend", "fake", "--inject", "detect=miss")
    start = records[0]
    assert (start["backend"], start["seed"], start["inject"], start["params"]) == ("fake", 0, "detect=miss",
                                                                                  {"object": "bottle"})
    assert set(start["tree_files"]) == {"pick.yaml", "look_and_grasp.yaml", "grasp_config.yaml", "grasp_attempt.yaml",
                                        "low_grasps.yaml", "back_off.yaml", "return_to.yaml", "cutlery.yaml",
                                        "flat_attempt.yaml"}  # the tree and every file it includes
    capsys.readouterr()
    assert main(["replay", str(trace)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == [f"replay of {trace} (pick on fake, seed 0, inject detect=miss): matches the recorded trace, "
                   f"{len(records)} records; FAILURE OBJECT_NOT_FOUND at {DETECT} after 3 ticks, as recorded"]


def test_a_trace_edited_by_hand_names_the_first_differing_record(trees: Path, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    records = _record(trees / "pick.yaml", tmp_path / "t.jsonl", "object=bottle", "--backend", "fake",
                      "--inject", "detect=miss")
    assert records[2]["tick"] == 2 and records[2]["status"][DETECT] == "FAILURE"
    records[2]["status"][DETECT] = "SUCCESS"  # as if the second detection had found the bottle
    records[3]["calls"][1]["outcome"] = "SUCCEEDED"  # a later difference, not the first
    edited = _write(tmp_path / "edited.jsonl", records)
    capsys.readouterr()
    assert main(["replay", str(edited)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[1] == (f"first difference at tick 2 (record 2), node {DETECT}, field status: "
                      "recorded SUCCESS, replayed FAILURE")


def test_a_changed_or_missing_tree_file_cannot_be_replayed(trees: Path, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    trace = tmp_path / "t.jsonl"
    _record(trees / "pick.yaml", trace, "object=bottle", "--backend", "fake", "--inject", "detect=miss")
    included = trees / "look_and_grasp.yaml"
    included.write_text(included.read_text() + "# an edit\n")
    capsys.readouterr()
    assert main(["replay", str(trace)]) == 2
    err = capsys.readouterr().err
    assert f"tree file {included} changed since the trace was written" in err and "Traceback" not in err
    included.unlink()
    assert main(["replay", str(trace)]) == 2
    assert f"tree file {included} is gone" in capsys.readouterr().err


def test_a_trace_without_run_options_cannot_be_replayed(trees: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    records = _record(trees / "pick.yaml", tmp_path / "t.jsonl", "object=bottle", "--backend", "fake",
                      "--inject", "detect=miss")
    for key in ("tree_file", "inject"):
        del records[0][key]
    old = _write(tmp_path / "old.jsonl", records)
    capsys.readouterr()
    assert main(["replay", str(old)]) == 2
    assert "the start record has no tree_file, inject" in capsys.readouterr().err
    assert main(["replay", str(_write(tmp_path / "ticks.jsonl", records[1:]))]) == 2
    assert "no start record" in capsys.readouterr().err


def test_first_difference_names_extra_records_and_list_items() -> None:
    start = {"kind": "start", "tree": "t"}
    tick = {"kind": "tick", "tick": 1, "t": 0.0,
            "calls": [{"backend": "motion", "method": "stop", "outcome": "None", "ms": 0.5, "node": "t/a"}]}
    end = {"kind": "end", "status": "SUCCESS", "wall_time_s": 1.0, "phases": {"tree": 0.1}}
    # wall times differ in every run: they are not a difference; floats compare at the golden digits
    same = [start, {**tick, "t": 1e-12, "calls": [{**tick["calls"][0], "ms": 9.0}]}, {**end, "wall_time_s": 2.0}]
    assert first_difference([start, tick, end], same) is None
    other = {**tick, "calls": [{**tick["calls"][0], "outcome": "CANCELED"}]}
    diff = first_difference([start, tick, end], [start, other, end])
    assert diff is not None and (diff.tick, diff.node, diff.field) == (1, "t/a", "calls[0]")
    diff = first_difference([start, tick, end], [start, tick, {**tick, "tick": 2}, end])
    assert diff is not None and str(diff) == ("first difference at tick 2 (record 2), field record: "
                                              "recorded an end record, replayed a tick record (tick 2)")
    diff = first_difference([start, tick], [start, tick, end])
    assert diff is not None and str(diff) == ("first difference at the end record (record 2), field record: "
                                              "recorded no record, replayed an end record")


@pytest.mark.slow
@pytest.mark.sim
@pytest.mark.skipif(not sim_available(), reason="the sim backend is not available")
def test_replay_of_a_sim_run(trees: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # a pick whose detections all miss on the real world (injected in front of the sim's perception):
    # a short run through the sim's motion, then the safe pose
    trace = tmp_path / "sim.jsonl"
    records = _record(trees / "pick.yaml", trace, "object=bottle", "--backend", "sim", "--seed", "3",
                      "--inject", "detect=miss")
    assert records[0]["backend"] == "sim" and records[-1]["oracle"] is not None
    capsys.readouterr()
    assert main(["replay", str(trace)]) == 0
    assert "matches the recorded trace" in capsys.readouterr().out


def test_runs_with_inputs_or_ready_backends_cannot_be_replayed(trees: Path, tmp_path: Path) -> None:
    from frida_bt.replay import NotReplayable, check_replayable

    records = _record(trees / "pick.yaml", tmp_path / "t.jsonl", "object=bottle", "--backend", "fake",
                      "--inject", "detect=miss")
    with pytest.raises(NotReplayable, match=r"blackboard inputs \(pick_result\), whose values a trace does not hold"):
        check_replayable("t.jsonl", [{**records[0], "inputs": ["pick_result"]}, *records[1:]])
    with pytest.raises(NotReplayable, match="backend 'custom'"):
        check_replayable("t.jsonl", [{**records[0], "backend": "custom"}, *records[1:]])


def test_a_scene_file_is_kept_absolute_and_checked(trees: Path, tmp_path: Path, repo_root: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    from frida_bt.replay import NotReplayable, check_replayable
    from frida_bt.trace import run_options

    scene = tmp_path / "scenes" / "mine.yaml"
    scene.parent.mkdir()
    shutil.copy(repo_root / "frida_bt" / "bench" / "scenes" / "cutlery_fork.yaml", scene)
    monkeypatch.chdir(tmp_path)
    options = run_options(trees / "pick.yaml", None, backend="sim", params={}, scene="scenes/mine.yaml",
                          inject=None, max_sim_time=60.0, search_path=(), inputs=None, realtime=False, gui=False)
    assert options["scene"] == str(scene)  # found again from any directory
    start = {"kind": "start", "tree": "pick", "seed": 0, **options}
    assert check_replayable("t.jsonl", [start]) is start
    scene.write_text(scene.read_text() + "# moved a cup\n")
    with pytest.raises(NotReplayable, match=f"scene file {scene} changed since the trace was written"):
        check_replayable("t.jsonl", [start])
    named = run_options(trees / "pick.yaml", None, backend="sim", params={}, scene="default", inject=None,
                        max_sim_time=60.0, search_path=(), inputs=None, realtime=False, gui=False)
    assert (named["scene"], named["scene_sha256"]) == ("default", None)  # a packaged scene, by name
