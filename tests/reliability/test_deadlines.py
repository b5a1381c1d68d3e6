"""Every backend call a leaf starts ends by its deadline with TIMEOUT at that leaf; the run's own limit still
runs the tree's safe stop, and the result says where the arm is."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt import run
from frida_bt.behaviours.base import DEADLINE_S
from frida_bt.constants import NAMED_POSES
from frida_bt.trace import Trace
from frida_bt.types import Code, FailureKind

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
LIMIT = 600.0


def _timed_out(trace: Trace) -> dict[str, str]:
    """Leaf path -> feedback of every leaf that failed TIMEOUT in the trace."""
    return {path: fb for rec in trace.records for path, fb in rec.get("feedback", {}).items()
            if fb.startswith("TIMEOUT:")}


@pytest.mark.parametrize(("script", "leaf", "backend"), [
    ("detect=hang", "detect", "perception"),
    ("grasps=hang", "generate_grasps", "grasping"),
    ("close=hang", "close_gripper", "gripper"),
    ("move_to_pose=hang", "pre_grasp", "motion"),  # the approach leaf
])
def test_a_hung_call_times_out_at_its_leaf_and_the_arm_returns_to_nav_pose(script: str, leaf: str, backend: str,
                                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    _short_deadlines(monkeypatch)
    trace = Trace(None, timings=False)
    params = {"object": "bottle", "detect_attempts": 1, "max_grasps": 1}  # fewer attempts: fewer ticks
    result = run(PICK, params, backends="fake", inject=script, trace=trace, max_sim_time=LIMIT)
    timed_out = _timed_out(trace)
    assert any(path.endswith(f"/{leaf}") for path in timed_out), timed_out
    assert all(f"after its {DEADLINE_S[backend]:g} s deadline" in fb
               for path, fb in timed_out.items() if path.endswith(f"/{leaf}"))
    assert result.status == "FAILURE" and result.sim_time_s < LIMIT  # ended by the deadlines, not the run's limit
    assert result.robot_state is not None and result.robot_state["at_pose"] == "nav_pose"
    assert result.robot_state["gripper"]["contact"] is False


def _short_deadlines(monkeypatch: pytest.MonkeyPatch) -> None:
    # The same rule with deadlines of a few seconds: a run of hung calls then takes hundreds of ticks,
    # not tens of thousands.
    for kind in DEADLINE_S:
        monkeypatch.setitem(DEADLINE_S, kind, 3.0)


def test_a_leaf_deadline_param_overrides_the_default(tree_file) -> None:
    tree = tree_file("""
        tree: t
        root:
          sequence:
            name: t
            children:
              - detect: {label: bottle, deadline: 2.5}
        """)
    result = run(tree, backends="fake", inject="detect=hang")
    assert result.failure is not None
    assert (result.failure.kind, result.failure.code, result.failure.node) == (FailureKind.TIMEOUT, Code.TIMEOUT,
                                                                                "t/detect")
    assert abs(result.sim_time_s - 2.5) < 0.03


def test_a_move_that_hangs_everywhere_leaves_the_result_saying_where_the_arm_is(monkeypatch: pytest.MonkeyPatch) -> None:
    _short_deadlines(monkeypatch)
    result = run(PICK, {"object": "bottle"}, backends="fake", inject="move_joints=hang")
    state = result.robot_state
    assert result.status == "FAILURE" and state is not None
    assert (state["at_pose"] is not None) == (state["nearest_pose_error_rad"] <= 0.02)
    assert len(state["joints"]) == 6 and state["nearest_pose"] in NAMED_POSES


def test_the_runs_limit_runs_the_trees_safe_stop() -> None:
    # detect would take 100 s (its own 30 s deadline would cut it); the 5 s run limit comes first and
    # must still bring the arm to nav_pose, by a move of 2 s.
    trace = Trace(None, timings=False)
    result = run(PICK, {"object": "bottle"}, backends="fake", inject="detect=ok~100;move_joints=ok,ok~2",
                 max_sim_time=5.0, trace=trace)
    assert result.failure is not None
    assert (result.failure.kind, result.failure.code, result.failure.node) == (FailureKind.TIMEOUT, "TIMEOUT", "pick")
    assert result.robot_state is not None and result.robot_state["at_pose"] == "nav_pose"
    moved = [c for rec in trace.records for c in rec.get("calls", []) if c["method"] == "move_joints"
             and "args" in c]
    assert "nav_pose" in moved[-1]["args"] or str(NAMED_POSES["nav_pose"][1])[:5] in moved[-1]["args"]
    assert 5.0 < result.sim_time_s < 5.0 + 10.0  # the safe stop took the 2 s move, not the 60 s grace
