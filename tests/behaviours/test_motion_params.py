"""Motion leaves share one Params base, and a move left at its defaults asks the backend for its own."""

from __future__ import annotations

import dataclasses
import math

import pytest

from frida_bt.behaviours.base import BEHAVIOURS
from frida_bt.behaviours.motion import MoveParams, PoseMove, SpeedParams
from frida_bt.errors import TreeConfigError
from frida_bt.trees import load_tree
from frida_bt.types import MotionOptions


def _pose_moves() -> dict[str, type]:
    return {name: cls for name, cls in BEHAVIOURS.items() if isinstance(cls, type) and issubclass(cls, PoseMove)}


def test_every_pose_move_takes_planner_allow_velocity_and_max_tilt_from_one_base() -> None:
    moves = _pose_moves()
    assert len(moves) >= 7
    for name, cls in moves.items():
        assert issubclass(cls.Params, MoveParams), name
        own = {f.name for f in dataclasses.fields(cls.Params)} - {f.name for f in dataclasses.fields(MoveParams)}
        assert not own & {"planner", "allow", "velocity", "max_tilt"}, name
    assert issubclass(BEHAVIOURS.get("move_joints").Params, SpeedParams)


def test_a_move_at_its_defaults_sends_absent_fields_and_its_params_otherwise() -> None:
    defaults = MoveParams()
    assert defaults.velocity is None and defaults.max_tilt is None
    assert MotionOptions() == MotionOptions(velocity=None, acceleration=None, planning_time=None,
                                            planning_attempts=None, max_tilt=None)


def test_velocity_zero_is_refused_where_it_is_written(tmp_path) -> None:
    path = tmp_path / "t.yaml"
    path.write_text("tree: t\nroot:\n  move_joints: {pose: table_stare, velocity: 0}\n")
    with pytest.raises(TreeConfigError) as info:
        load_tree(path, {})
    [problem] = info.value.problems
    assert str(problem.mark).startswith(f"{path}:3:")
    assert "velocity" in problem.message and "below the minimum 0.01" in problem.message


def test_the_options_of_a_pose_move_come_from_its_params(kit) -> None:
    assert kit.leaf("lift").options() == MotionOptions(planner_id="cartesian")
    options = kit.leaf("lift", max_tilt=15.0, velocity=0.2, allow=("table",)).options()
    assert options.velocity == 0.2 and options.allowed_contacts == ("table",)
    assert math.isclose(options.max_tilt, math.radians(15.0))
