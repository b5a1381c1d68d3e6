"""run(): the tick loop, results, cancellation, limits, phases and the world step."""

from __future__ import annotations

import threading
from typing import Any

from frida_bt.clock import SimClock
from frida_bt.runtime import run
from frida_bt.types import FailureKind



def test_success_counts_ticks_and_sim_time(make_tree: Any, backends: dict[str, Any], motion: Any) -> None:
    # move (2 polls) then move_2 (3 polls): tick 1 R, 2 S+start move_2, 3 R, 4 R... the sequence ends on tick 4.
    result = run(make_tree({"ticks": 2}, {"ticks": 3}), backends=backends, seed=7)
    assert result.status == "SUCCESS" and result.failure is None
    assert result.ticks == 4
    assert abs(result.sim_time_s - 3 * 0.02) < 1e-12  # the clock moves between ticks only
    assert result.outputs == {"count": 3}
    assert result.seed == 7
    assert motion.log == ["move 2", "move 3", "stop"]  # the run ends with the arm stopped
    assert set(result.phases) == {"Move", "tree"}  # by behaviour type; unregistered leaves by class name
    assert result.exit_code == 0


def test_failure_carries_code_and_node(make_tree: Any, backends: dict[str, Any]) -> None:
    result = run(make_tree({"ticks": 1}, {"fail": "PLAN_FAILED"}), backends=backends)
    assert result.status == "FAILURE"
    assert result.failure is not None
    assert (result.failure.kind, result.failure.code, result.failure.node) == (
        FailureKind.PLANNING, "PLAN_FAILED", "task/move_2")
    assert result.to_json()["failure"] == {"kind": "PLANNING", "code": "PLAN_FAILED", "message": "told to fail",
                                           "node": "task/move_2"}
    assert result.exit_code == 1


def test_cancel_event_stops_running_job_and_arm(make_tree: Any, backends: dict[str, Any], motion: Any) -> None:
    cancel = threading.Event()

    def on_tick(view: Any) -> None:
        if view.tick == 3:
            cancel.set()

    result = run(make_tree({"ticks": 100}), backends=backends, cancel=cancel, on_tick=on_tick)
    assert result.status == "CANCELED"  # stopped from outside, not a task failure
    assert result.failure is not None and result.failure.kind is FailureKind.CANCELED
    assert result.ticks == 3
    assert motion.log == ["move 100", "cancel 100", "stop"]


def test_cancel_callable(make_tree: Any, backends: dict[str, Any]) -> None:
    calls = []
    result = run(make_tree({"ticks": 100}), backends=backends, cancel=lambda: calls.append(1) or len(calls) > 5)
    assert result.failure is not None and result.failure.code == "CANCELED"
    assert result.ticks == 5


def test_max_sim_time_fails_with_timeout(make_tree: Any, backends: dict[str, Any], motion: Any) -> None:
    result = run(make_tree({"ticks": 10_000}), backends=backends, max_sim_time=1.0)
    assert result.failure is not None
    assert (result.failure.kind, result.failure.code, result.failure.node) == (FailureKind.TIMEOUT, "TIMEOUT", "task")
    assert result.ticks == 52  # t = 0.00 .. 1.00 (51 ticks), then one in which the safe stop fails the move
    assert motion.log[-2:] == ["cancel 10000", "stop"]


class FakeWorld:
    control_period = 0.05

    def __init__(self) -> None:
        self.steps = 0
        self.closed = False

    def step(self, dt: float) -> float:
        self.steps += 1
        return dt

    def oracle(self, **run: Any) -> dict[str, Any]:
        return {"lifted": True, "steps": self.steps, **run}

    def close(self) -> None:
        self.closed = True


def test_world_is_stepped_each_period_and_reports_an_oracle(make_tree: Any, motion: Any) -> None:
    world, clock = FakeWorld(), SimClock()
    result = run(make_tree({"ticks": 4}), backends={"motion": motion, "world": world, "clock": clock})
    assert result.ticks == 4
    assert world.steps == 3
    assert abs(result.sim_time_s - 0.15) < 1e-12
    assert result.oracle == {"lifted": True, "steps": 3, "status": "SUCCESS", "params": {}}
    assert "world.step" in result.phases
    assert not world.closed  # the caller's backends stay the caller's


def test_to_json_has_design_fields(make_tree: Any, backends: dict[str, Any]) -> None:
    data = run(make_tree({"ticks": 1}), backends=backends).to_json()
    assert list(data) == ["status", "failure", "outputs", "ticks", "sim_time_s", "wall_time_s", "phases", "seed",
                          "oracle", "robot_state", "failures"]
    assert data["outputs"] == {"count": 1} and data["oracle"] is None


def test_realtime_paces_sim_time_to_the_wall_clock(make_tree: Any, backends: dict[str, Any]) -> None:
    result = run(make_tree({"ticks": 6}), backends=backends, realtime=True)
    assert result.ticks == 6
    assert result.wall_time_s >= 5 * 0.02 - 0.005  # five periods between six ticks, slept out


def test_wall_clock_ticks_at_the_control_rate(make_tree: Any, motion: Any) -> None:
    from frida_bt.clock import WallClock

    result = run(make_tree({"ticks": 3}), backends={"motion": motion}, clock=WallClock())
    assert result.ticks == 3
    assert result.sim_time_s >= 2 * 0.02 - 0.005  # a robot's clock: real seconds passed between ticks


def test_params_with_a_loaded_tree_are_refused(make_tree: Any, backends: dict[str, Any]) -> None:
    import pytest

    from frida_bt.errors import UsageError

    with pytest.raises(UsageError, match="params go to load_tree"):
        run(make_tree({"ticks": 1}), {"object": "cup"}, backends=backends)
