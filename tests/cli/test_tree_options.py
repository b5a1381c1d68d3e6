"""The tree options every command shares: -I DIR, frida:<file> names, every problem at once."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest

from frida_bt.bench import load as load_bench
from frida_bt.cli import main

BROKEN = """
tree: broken
params:
  object: {type: str, required: true}
root:
  sequence:
    - detcet: {label: $object}
    - retry: {attempts: 0, child: open_gripper}
    - move_joints: {pose: nowhere, velocty: 0.5}
    - include: {tree: missing.yaml}
"""


def _lib(tree_file: Callable[..., Path]) -> tuple[Path, Path]:
    top = tree_file("tree: top\nroot:\n  sequence:\n    - include: {tree: grip.yaml}\n", "proj/top.yaml")
    tree_file("tree: grip\nroot: open_gripper\n", "lib/grip.yaml")
    return top, top.parent.parent / "lib"


def test_minus_i_on_validate_render_and_run(tree_file: Callable[..., Path],
                                            capsys: pytest.CaptureFixture[str]) -> None:
    top, lib = _lib(tree_file)
    assert main(["validate", str(top)]) == 2
    assert "included tree 'grip.yaml' not found" in capsys.readouterr().err
    assert main(["validate", "-I", str(lib), str(top)]) == 0
    assert main(["render", str(top), "--include-dir", str(lib)]) == 0
    assert "grip" in capsys.readouterr().out
    assert main(["run", str(top), "-I", str(lib), "--backend", "fake", "-q", "--json", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "SUCCESS"


def test_minus_i_on_the_tree_bench(tree_file: Callable[..., Path], capsys: pytest.CaptureFixture[str]) -> None:
    top, lib = _lib(tree_file)
    assert main(["bench", str(top), "-I", str(lib), "--backend", "fake", "--scenes", "2", "--json", "-"]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["scenes"] == 2 and line["success_rate"] == 1.0


def test_packaged_trees_by_name_on_the_command_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", "frida:pick.yaml", "frida:place.yaml"]) == 0
    assert capsys.readouterr().out.splitlines() == ["ok: frida:pick.yaml", "ok: frida:place.yaml"]
    assert main(["run", "frida:pick.yaml", "object=bottle", "--backend", "fake", "-q", "--json", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["outputs"]["pick_result"]["object_name"] == "bottle"
    assert main(["validate", "frida:pik.yaml"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: frida:pik.yaml: no such packaged tree") and "frida:pick.yaml" in err


def test_run_reports_every_problem_validate_reports(tree_file: Callable[..., Path],
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    bad = tree_file(BROKEN, "broken.yaml")
    assert main(["validate", str(bad)]) == 2
    from_validate = capsys.readouterr().err
    assert main(["run", str(bad), "object=cup", "--backend", "fake"]) == 2
    from_run = capsys.readouterr().err
    errors = [line for line in from_validate.splitlines() if line.startswith("error: ")]
    # detcet and missing.yaml (the loader's), and what only the planner sees: attempts, pose, velocty
    assert len(errors) == 5
    assert [line for line in from_run.splitlines() if line.startswith("error: ")] == errors
    assert "Traceback" not in from_run


def test_validate_prefixes_each_problem_with_error(tree_file: Callable[..., Path],
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    bad = tree_file(BROKEN, "broken.yaml")
    main(["validate", str(bad)])
    lines = capsys.readouterr().err.splitlines()
    assert all(line.startswith(("error: ", "    hint: ")) for line in lines), lines
    assert lines[0].startswith(f"error: {bad}:")


def test_the_load_bench_names_ten_thousand_siblings(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "load", "--nodes", "300", "--repeat", "1", "--json", "-"]) == 0
    line = json.loads(capsys.readouterr().out)
    assert line["bench"] == "load" and line["nodes"] == 300 and line["us_per_node"] > 0
    assert load_bench.tree_text(3, "open_gripper").splitlines()[-3:] == ["    - open_gripper"] * 3


def test_same_typed_siblings_are_numbered_in_file_order(tree_file: Callable[..., Path]) -> None:
    from frida_bt.trees import load_spec

    path = tree_file(load_bench.tree_text(10_000, "open_gripper"), "many.yaml")
    names = [c.name for c in load_spec(path).root.children]
    assert names[:3] == ["open_gripper", "open_gripper_2", "open_gripper_3"]
    assert names[-1] == "open_gripper_10000" and len(set(names)) == 10_000
