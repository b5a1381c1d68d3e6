"""Bad input exits 2 with one located message and a hint, never a traceback (and before any run starts)."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt.cli import main

PICK = ["run", str(Path(__file__).resolve().parents[2] / "trees/pick.yaml"), "object=bottle", "-q"]
FAKE_PICK = [*PICK, "-b", "fake"]

SCENES = {  # file text, the place of the problem, what the message says
    "bytes": (b"\x89PNG\r\n\x1a\n\x00\x00", "1:1", "not UTF-8 text"),
    "unclosed": (b"name: [unclosed\n", "2:1", "not valid YAML"),
    "python_tag": (b"name: t\nobjects:\n  - !!python/object/apply:os.system [echo]\n", "3:5",
                   "YAML tag '!!python/object/apply:os.system' is not allowed"),
    "not_a_number": (b"name: t\nobjects:\n  - {kind: bottle, x: abc}\n", "3:23", "got 'abc'"),
    "shelf_level": (b"name: t\nshelf: {centre: [0.0, -0.68], size: [0.7, 0.3], levels: [0.02, 0.42], height: 0.95}\n"
                    b"objects:\n  - {kind: bottle, support: shelf, level: 9}\n", "4:43", "shelf level 9 does not exist"),
    "robot_pair": (b"name: t\nrobot: [1, 2]\n", "2:8", "robot must be a named pose or six joint values"),
    "objects_number": (b"name: t\nobjects: 5\n", "2:10", "objects must be a list, got 5"),
    "nan": (b"name: t\nobjects:\n  - {kind: bottle, x: .nan}\n", "3:23", "expected a finite number"),
    "off_table": (b"name: t\nobjects:\n  - {kind: bottle, x: 3, y: 3}\n", "3:5", "'bottle' at (3, 3) is off the table"),
    "in_base": (b"name: t\nobjects:\n  - {kind: bottle, x: 0, y: 0}\n", "3:5", "inside FRIDA's base"),
    "same_name": (b"name: t\nobjects:\n  - {kind: bottle, name: a}\n  - {kind: can, name: a}\n", "4:23",
                  "two objects are named 'a'"),
}


@pytest.mark.parametrize("case", sorted(SCENES))
@pytest.mark.parametrize("command", ["run", "scene"])
def test_a_bad_scene_file_is_one_located_error(case: str, command: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    text, where, message = SCENES[case]
    scene = tmp_path / f"{case}.yaml"
    scene.write_bytes(text)
    argv = [*PICK, "--scene", str(scene)] if command == "run" else ["scene", str(scene)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    first = err.splitlines()[0]
    assert first.startswith(f"error: {scene}:{where}: ") and message in first, err
    assert "hint: " in err


FLAGS = {  # argv after the fake pick, what the message starts with, what it says
    "seed": (["--seed", "-1"], "error: --seed -1: ", "a seed is a whole number"),
    "huge_repeat": (["--inject", "detect=miss*99999999999999"], "error: fake script: 'miss*99999999999999' for detect",
                    "repeats an outcome 1 to 10000 times"),
    "zero_repeat": (["--inject", "detect=miss*0"], "error: fake script: 'miss*0' for detect", "hint:"),
    "empty_entries": (["--inject", ";;;"], "error: fake script ';;;': an empty entry", "hint:"),
    "unknown_code": (["--inject", "detect=fail:PLAN_FAILD"], "error: fake script: unknown failure code 'PLAN_FAILD'",
                     "did you mean 'PLAN_FAILED'?"),
    "negative_limit": (["--max-sim-time", "-1"], "error: --max-sim-time -1: ", "hint: --max-sim-time 600"),
    "nan_limit": (["--max-sim-time", "nan"], "error: --max-sim-time nan: ", "hint: --max-sim-time 600"),
    "empty_param": (["object="], "error: param 'object' has an empty value", "hint:"),
    "repeated_param": (["object=cup"], "error: param 'object' is given twice", "hint:"),
}


@pytest.mark.parametrize("case", sorted(FLAGS))
def test_a_bad_flag_or_param_is_one_message_with_a_hint(case: str, capsys: pytest.CaptureFixture[str]) -> None:
    extra, start, says = FLAGS[case]
    assert main([*FAKE_PICK, *extra]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(start) and says in err, err


@pytest.mark.parametrize("argv", [["scene", "default", "--seed", "-1"], ["bench", "ik", "--seed", "-1"]])
def test_a_negative_seed_is_refused_by_every_command(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --seed -1: a seed is a whole number") and "Traceback" not in err


OUTPUTS = {  # the path (under tmp_path unless absolute), what the message says
    "missing_dir": ("nodir/out", "directory {tmp}/nodir does not exist; hint: mkdir -p"),
    "file_as_dir": ("afile/out", "{tmp}/afile is a file, not a directory"),
    "full_device": ("/dev/full", "cannot be written (the device is full)"),
    "a_directory": ("", "is a directory"),
}


@pytest.mark.parametrize("flag", ["--json", "--trace", "--record"])
@pytest.mark.parametrize("case", sorted(OUTPUTS))
def test_an_unwritable_output_is_refused_before_the_run(flag: str, case: str, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    if case == "full_device" and not Path("/dev/full").exists():
        pytest.skip("no /dev/full on this system")
    (tmp_path / "afile").write_text("")
    name, says = OUTPUTS[case]
    path = name if name.startswith("/") else str(tmp_path / name)
    assert main([*FAKE_PICK, flag, path.rstrip("/")]) == 2
    out = capsys.readouterr()
    assert out.err.startswith(f"error: {flag} {path.rstrip('/')}: ") and says.format(tmp=tmp_path) in out.err, out.err
    assert "Traceback" not in out.err
    assert "SUCCESS" not in out.out  # refused before the run, not after it


def test_trace_show_on_an_empty_file_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    empty = tmp_path / "t.jsonl"
    empty.write_text("")
    assert main(["trace", "show", str(empty)]) == 2
    assert capsys.readouterr().err.startswith(f"error: {empty}: the trace is empty")


def test_the_scene_checker_needs_no_pybullet() -> None:
    import subprocess
    import sys

    code = ("import sys; sys.modules['pybullet'] = None\n"
            "from frida_bt.backends.sim import scenes\n"
            "scenes.load_spec('shelf'); scenes.generate('clutter', 3)\n"
            "assert 'pybullet' not in [m for m in sys.modules if sys.modules[m] is not None]\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
