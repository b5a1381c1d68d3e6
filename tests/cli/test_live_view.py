"""The live view of `frida-bt run`: the running branch, the failures so far and a progress line, in 40 lines."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import py_trees
import pytest
from py_trees.common import Status
from rich.console import Console

from frida_bt.backends import make_backends
from frida_bt.cli import main
from frida_bt.cli_view import LiveTree
from frida_bt.live import MAX_LINES, Progress, render_branch
from frida_bt.runtime import run

SMALL = Path(__file__).with_name("small.yaml")
"""A guard over a slow move, then a detection retried twice."""

# moves last 0.1 s (five ticks), so the view has running leaves to show; one grasp slips
SLOW = "move_joints=ok~0.1;move_to_pose=ok~0.1;close=slip,ok"


def _frames(tree: Path, params: dict[str, Any], backends: Any = "fake", inject: str | None = SLOW,
            **kw: Any) -> list[tuple[str, list[str]]]:
    """Run the tree and return, after each tick, the live frame and the names of the running leaves."""
    live = LiveTree(Console(file=io.StringIO(), width=120), mode="branch")
    frames: list[tuple[str, list[str]]] = []

    def on_tick(view: Any) -> None:
        live.update(view)
        running = [n.name for n in view.root.iterate() if not n.children and n.status is Status.RUNNING]
        frames.append((live.frame(view), running))

    if isinstance(backends, str):
        backends = make_backends(backends, seed=0, inject=inject)
    run(tree, params, backends=backends, on_tick=on_tick, **kw)
    return frames


def _check(frames: list[tuple[str, list[str]]]) -> None:
    assert frames
    for text, running in frames:
        lines = text.splitlines()
        assert len(lines) <= MAX_LINES, text
        for name in running:
            assert any(f"] {name}  (" in line for line in lines[1:]), (name, text)


@pytest.mark.parametrize("tree,params", [
    ("pick.yaml", {"object": "bottle"}),
    ("pick.yaml", {"object": "fork"}),
    ("pour.yaml", {"object": "bottle"}),
    ("go_to_hand.yaml", {}),
    ("manipulation.yaml", {"task_type": "pick_and_place", "object": "bottle"}),
], ids=["pick", "pick_cutlery", "pour", "go_to_hand", "pick_and_place"])
def test_every_frame_fits_40_lines_and_names_the_running_leaves(trees_dir: Path, tree: str,
                                                                params: dict[str, Any]) -> None:
    frames = _frames(trees_dir / tree, params)
    _check(frames)
    assert sum(1 for _, running in frames if running) > len(frames) // 2  # the moves ran over several ticks


def test_place_frames(trees_dir: Path) -> None:
    backends = make_backends("fake", seed=0, inject=SLOW)
    picked = run(trees_dir / "pick.yaml", {"object": "bottle"}, backends=backends)
    _check(_frames(trees_dir / "place.yaml", {}, backends=backends,
                   inputs={"pick_result": picked.outputs["pick_result"]}))


def test_a_pick_frame_mid_grasp(trees_dir: Path) -> None:
    frames = _frames(trees_dir / "pick.yaml", {"object": "bottle"})
    text, running = next((t, r) for t, r in frames if "attempts 1" in t.splitlines()[0] and r)
    lines = text.splitlines()
    assert lines[0].startswith("tick ") and " phase " in lines[0] and lines[0].endswith("failed 0")
    assert lines[1] == "[*] pick"
    assert lines[2] == "  [*] pick_or_recover"
    # the slip: the grasp's holding check failed once, and the view keeps it after its branch restarted
    after = next(t for t, r in frames if "failed 1" in t.splitlines()[0] and r)
    assert "failed so far (latest first):" in after
    assert any(line.startswith("  x holding @") and "GRASP_FAILED" in line for line in after.splitlines())


def test_the_frame_of_a_small_tree() -> None:
    frames = _frames(SMALL, {}, inject="move_joints=ok~0.1;detect=miss,ok")
    assert frames[2][0].splitlines() == [
        "tick 3  t=0.04 s  phase move_joints  failed 0",
        "[*] small",
        "  [*] watched",
        "    [*] to_stare  (move_joints): move_joints: running",
    ]
    assert frames[-1][0].splitlines() == [
        "tick 7  t=0.12 s  phase -  failed 1",
        "[o] small",
        "failed so far (latest first):",
        "  x detect @6: OBJECT_NOT_FOUND: fake detect: scripted miss  (small/find/detect)",
    ]


class _Fails(py_trees.behaviour.Behaviour):
    """A leaf that fails with a recorded failure, as frida's leaves do."""

    failure = "recorded"

    def update(self) -> Status:
        self.feedback_message = "told to"
        return Status.FAILURE


def test_many_failures_still_fit() -> None:
    root = py_trees.composites.Selector("many", memory=False, children=[_Fails(f"leaf_{i}") for i in range(80)])
    tree = py_trees.trees.BehaviourTree(root)
    progress = Progress(root)
    tree.add_visitor(progress)
    tree.tick()
    lines = render_branch(root, progress, 1, 0.0, width=60).splitlines()
    assert len(lines) == MAX_LINES
    assert lines[0] == "tick 1  t=0.00 s  phase -  failed 80"
    assert lines[3].startswith("  x leaf_79 @1: told to")  # latest first
    assert lines[-1] == "  ... and 44 more"
    assert max(len(line) for line in lines) <= 60


def test_run_live_flag(capsys: pytest.CaptureFixture[str]) -> None:
    small = str(SMALL)
    assert main(["run", small, "--backend", "fake"]) == 0
    assert "[o] small" in capsys.readouterr().out  # the branch view's last frame, in a log
    assert main(["run", small, "--backend", "fake", "--live", "full"]) == 0
    assert "is_bottle" in capsys.readouterr().out  # the whole tree
    assert main(["run", small, "--backend", "fake", "-q"]) == 0
    assert "[o] small" not in capsys.readouterr().out
    assert main(["run", small, "--backend", "fake", "--live", "some"]) == 2
    assert "unknown --live 'some'; known: branch, full" in capsys.readouterr().err
