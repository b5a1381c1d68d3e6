"""After a cancel the caller chooses: hold where the arm is, or let the tree take it to its safe pose."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt import run
from frida_bt.backends.fake import make_fake_backends
from frida_bt.constants import NAMED_POSES
from frida_bt.errors import UsageError

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
SLOW_MOVES = "move_to_pose=ok~1"  # each pose move takes 1 s: a cancel lands mid-motion


def _cancel_mid_approach(kw: dict) -> callable:
    clock = kw["clock"]
    started = {"t": None}

    def cancel() -> bool:
        if started["t"] is None and kw["motion"].world.calls.count("move_to_pose") == 1:
            started["t"] = clock.now()
        return started["t"] is not None and clock.now() >= started["t"] + 0.5
    return cancel


@pytest.mark.parametrize(("policy", "ends_at"), [("hold", "table_stare"), ("safe_pose", "nav_pose")])
def test_the_caller_chooses_what_a_cancel_does(policy: str, ends_at: str) -> None:
    kw = make_fake_backends(SLOW_MOVES)
    result = run(PICK, {"object": "bottle"}, backends=kw, cancel=_cancel_mid_approach(kw), after_cancel=policy)
    assert result.status == "CANCELED" and result.failure is not None and result.failure.code == "CANCELED"
    assert kw["motion"].world.calls.count("move_to_pose") == 1  # nothing else of the task started
    # The fake's pose moves end where they go; its joints stay at the last joint move (table_stare) when
    # held, and the safe pose branch brings them to nav_pose.
    assert kw["motion"].world.joints == NAMED_POSES[ends_at]
    assert result.robot_state is not None and result.robot_state["at_pose"] == ends_at


def test_an_unknown_policy_is_refused() -> None:
    with pytest.raises(UsageError, match="after_cancel must be 'hold' or 'safe_pose'"):
        run(PICK, {"object": "bottle"}, backends="fake", after_cancel="later")
