"""render TREE --trace TRACE: the path a real run took, coloured; a trace of another tree is refused."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from frida_bt.cli import main
from frida_bt.testing.goldens import Goldens

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
PLACE = PICK.with_name("place.yaml")
TINY = """tree: tiny
description: two moves
root:
  sequence:
    name: tiny
    children:
      - move_joints: {pose: table_stare}
      - open_gripper
"""


@pytest.fixture(scope="module")
def slip_trace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fake pick whose first grasp closes on nothing: it backs off and the next candidate holds."""
    trace = tmp_path_factory.mktemp("trace") / "pick.jsonl"
    assert main(["run", str(PICK), "object=bottle", "--backend", "fake", "--inject", "close=slip,ok",
                 "--trace", str(trace), "-q"]) == 0
    return trace


def _render(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    assert main(["render", *args]) == 0
    return capsys.readouterr().out


def test_the_text_render_marks_what_the_run_did_at_each_node(slip_trace: Path, goldens: Goldens,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    drawn = _render(capsys, str(PICK), "--trace", str(slip_trace), "--format", "ascii", "--depth", "9")
    goldens.check("pick.slip.path.txt", drawn)  # exact text
    lines = {line.strip().split("  ")[0]: line for line in drawn.splitlines()}
    assert lines["{-} pick"].endswith("[S] success")
    assert lines["{o} pick_or_recover"].endswith("[S] success")
    assert lines["-^- on_failure"].endswith("[ ] not run")  # the recovery was not needed
    assert lines["--> is_cutlery"].endswith("[n] no")  # a branch choice answered no: not a failure
    assert lines["{-} cutlery"].endswith("[ ] not run")


def test_the_picture_fills_each_node_by_status_and_fades_the_rest(slip_trace: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    dot = _render(capsys, str(PICK), "--trace", str(slip_trace), "--format", "dot")
    fills = dict(re.findall(r'^"([^"]+)" \[.*?fillcolor="(#[0-9a-f]{6})"', dot, flags=re.M))
    assert fills["pick"] == "#66bb6a"  # success
    assert fills["pick_pick_or_recover_on_failure"] == "#f7f7f7"  # never ran: faded
    assert fills["pick_occupancy_scan_is_true"] == "#ffe0b2"  # answered no
    # the slipped grasp: its closing leaf's last status is a failure somewhere in the frontal attempts
    assert "#e53935" in fills.values()
    faded_edges = re.findall(r'-> "[^"]+" \[color="#d8d8d8"', dot)
    assert faded_edges, "edges into nodes that never ran are faded too"


def test_a_png_of_the_path_is_drawn(slip_trace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "path.png"
    assert main(["render", str(PICK), "--trace", str(slip_trace), "--format", "png", "--depth", "4",
                 "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


def test_a_trace_of_another_tree_is_refused_at_its_start_record(slip_trace: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", str(PLACE), "--trace", str(slip_trace)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {slip_trace}:1: the trace is of tree 'pick', not 'place'; hint: draw the tree "
                          f"the trace ran ({PICK})")


def test_a_trace_of_the_tree_before_it_changed_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tree, trace = tmp_path / "tiny.yaml", tmp_path / "tiny.jsonl"
    tree.write_text(TINY)
    assert main(["run", str(tree), "--backend", "fake", "--trace", str(trace), "-q"]) == 0
    capsys.readouterr()
    assert _render(capsys, str(tree), "--trace", str(trace)).splitlines() == [
        "{-} tiny  ✔ success", "    --> move_joints  ✔ success", "    --> open_gripper  ✔ success"]
    tree.write_text(TINY.replace("open_gripper", "close_gripper"))
    assert main(["render", str(tree), "--trace", str(trace)]) == 2
    assert capsys.readouterr().err.startswith(
        f"error: {trace}:1: node 'tiny/open_gripper' of the trace is not in the tree (1 of the trace's nodes "
        "missing, 1 new): the tree changed since the run")


@pytest.mark.parametrize(("text", "message"), [
    ('{"kind": "tick", "tick": 1}\n', "{trace}:1: no start record"),
    ('{"kind": "start", "tree": "pick"}\n{oops\n', "{trace}:2:2: not a JSON record"),
])
def test_a_file_that_is_not_a_trace_is_refused_with_its_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                             text: str, message: str) -> None:
    trace = tmp_path / "bad.jsonl"
    trace.write_text(text)
    assert main(["render", str(PICK), "--trace", str(trace)]) == 2
    assert capsys.readouterr().err.startswith("error: " + message.format(trace=trace))
