"""frida-bt commands: outputs, JSON and exit codes (0 success, 1 task failed, 2 bad input)."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from frida_bt.cli import main


def test_run_json_to_stdout_only(mini_tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(mini_tree), "object=bottle", "--backend", "fake", "--json", "-"])
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # nothing but the JSON on stdout
    assert code == 0
    assert data["status"] == "SUCCESS" and data["failure"] is None
    assert data["outputs"]["pick_result"]["object_name"] == "bottle"
    assert set(data["phases"]) == {"move_joints", "detect", "cluster_object", "generate_grasps", "move_to_grasp",
                                   "close_gripper", "make_pick_result", "lift", "tree"}


def test_run_task_failure_exits_1(mini_tree: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.json"
    code = main(["run", str(mini_tree), "object=bottle", "--backend", "fake", "--inject", "detect=miss",
                 "--json", str(out), "-q"])
    data = json.loads(out.read_text())
    assert code == 1
    assert data["failure"]["code"] == "OBJECT_NOT_FOUND"
    assert data["failure"]["kind"] == "PERCEPTION"
    assert data["ticks"] == 3  # retry: three attempts, one per tick
    assert "FAILURE" in capsys.readouterr().out


def test_bad_param_exits_2_with_the_valid_ones(mini_tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(mini_tree), "objet=bottle", "--backend", "fake"]) == 2
    err = capsys.readouterr().err
    assert f"{mini_tree}: unknown param 'objet'" in err
    assert "object: str (required)" in err
    assert "Traceback" not in err


def test_unknown_behaviour_reports_file_line_col(tree_file: Callable[..., Path],
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    bad = tree_file("""
        tree: bad
        root:
          sequence:
            children:
              - detcet: {label: cup}
        """)
    assert main(["run", str(bad), "--backend", "fake"]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:5:9: unknown behaviour 'detcet'" in err
    assert "did you mean 'detect'?" in err
    assert main(["validate", str(bad)]) == 2
    # validate prints each problem as run does: 'error:' first, as docs/cli.md shows
    assert capsys.readouterr().err.startswith(f"error: {bad}:5:9: unknown behaviour 'detcet'")


def test_validate_ok(mini_tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(mini_tree)]) == 0
    assert capsys.readouterr().out.strip() == f"ok: {mini_tree}"


def test_without_the_sim_bundle(mini_tree: Path, monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture[str]) -> None:
    import frida_bt.backends

    monkeypatch.setattr(frida_bt.backends, "sim_available", lambda: False)
    assert main(["run", str(mini_tree), "object=bottle", "--backend", "sim"]) == 2
    assert "backend 'sim' is not available yet" in capsys.readouterr().err
    assert main(["run", str(mini_tree), "object=bottle", "-q"]) == 0  # the default falls back to the fakes
    assert "using --backend fake" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["run", "{tree}", "object=bottle", "--backend", "nope"],
    ["run", "{tree}", "object=bottle", "--seed", "x"],
    ["run", "no/such.yaml"],
    ["run"],
    ["frobnicate"],
    ["bench", "nope"],
    ["trace", "show", "no/such.jsonl"],
])
def test_bad_input_exits_2(argv: list[str], mini_tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([a.replace("{tree}", str(mini_tree)) for a in argv]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_console_script_exit_codes(mini_tree: Path) -> None:
    exe = Path(sys.executable).with_name("frida-bt")
    ok = subprocess.run([str(exe), "run", str(mini_tree), "object=bottle", "--backend", "fake", "-q"],
                        capture_output=True, text=True, timeout=120)
    bad = subprocess.run([str(exe), "run", str(mini_tree), "--backend", "fake"], capture_output=True, text=True,
                         timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert bad.returncode == 2 and "param 'object'" in bad.stderr


def test_trace_file_and_trace_show(mini_tree: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    trace = tmp_path / "t.jsonl"
    assert main(["run", str(mini_tree), "object=bottle", "--backend", "fake", "--trace", str(trace), "-q",
                 "--inject", "move_joints=ok~0.04"]) == 0
    capsys.readouterr()
    assert main(["trace", "show", str(trace)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "mini: SUCCESS after 3 ticks, 0.04 s sim"
    assert lines[1].startswith("legend: R@3 running from tick 3")
    assert lines[2].split() == ["mini", "R@1", "S@3"]
    assert lines[3].split() == ["move_joints", "R@1", "S@3"]


def test_list_describes_behaviours(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list", "--json"]) == 0
    catalog = {b["name"]: b for b in json.loads(capsys.readouterr().out)}
    detect = catalog["detect"]
    assert detect["kind"] == "action"
    assert [p["name"] for p in detect["params"]][0] == "label"
    assert any(o["key"] == "target" for o in detect["outputs"])
    assert main(["list"]) == 0
    assert "detect (action)" in capsys.readouterr().out


def test_bench_tick(mini_tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "tick", "--tree", str(mini_tree), "--blocks", "3", "--ticks", "20", "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["visited_per_tick"] == data["py_trees_visited_per_tick"] == 5  # wrapper..try_each..close_gripper
    assert data["nodes"] == data["py_trees_nodes"] == 13  # the mirror is as big: py_trees walks every node a tick
    assert data["depth"] == data["py_trees_depth"] == 5  # and as deep: its walk is a recursive generator
    assert data["n"] == 60 and data["ratio"] > 0 and data["paired_ratio"] > 0


def test_bench_tick_mirrors_a_guard_on_the_steady_path(capsys: pytest.CaptureFixture[str]) -> None:
    # pick.yaml's steady RUNNING path passes through the 'undisturbed' guard (a composite that is
    # neither a sequence nor a selector): the mirror must keep the nodes beneath it.
    tree = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
    assert main(["bench", "tick", "--tree", str(tree), "object=bottle", "--blocks", "2", "--ticks", "10",
                 "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["visited_per_tick"] == data["py_trees_visited_per_tick"] == 19  # the if, grasp_config, take levels
    assert data["nodes"] == data["py_trees_nodes"] and data["depth"] == data["py_trees_depth"]


def test_bench_tree_counts_failures_and_branches(mini_tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", str(mini_tree), "object=bottle", "--scenes", "4", "--backend", "fake",
                 "--inject", "detect=miss*3,ok", "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    # One fake world per run: every run sees detect miss three times and fails after three attempts.
    assert (data["scenes"], data["successes"], data["failures"]) == (4, 0, {"OBJECT_NOT_FOUND": 4})
    assert data["wilson_low"] == 0.0 and data["wilson_high"] == pytest.approx(0.4899, abs=1e-4)
    assert data["branches"] == {"mini/retry": 4}
