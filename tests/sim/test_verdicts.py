"""The oracle judges the run's objects: the ``object`` param, every object the params name, how the run ended."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from frida_bt.runtime import run

pytestmark = pytest.mark.sim

TREES = Path(__file__).resolve().parents[2] / "trees"


def test_an_absent_object_is_judged_absent_and_the_untouched_bottle_is_not_placed() -> None:
    result = run(TREES / "pick.yaml", {"object": "unicorn"}, backends="sim", scene="default", seed=0)
    assert result.status == "FAILURE"
    oracle = result.oracle
    assert oracle is not None
    assert oracle["target"] is None and oracle["placed_ok"] is None and not oracle["lifted"]
    assert oracle["objects"]["unicorn"]["target"] is None
    assert oracle["objects"]["unicorn"]["placed_ok"] is None
    assert "bottle" not in oracle["objects"]


def test_a_canceled_pour_judges_both_of_its_objects_and_places_nothing() -> None:
    cancel = threading.Event()
    ticks = []

    def stop_soon(view: object) -> None:
        ticks.append(view)
        if len(ticks) == 3:
            cancel.set()

    result = run(TREES / "pour.yaml", {"object": "cup", "bowl": "bowl"}, backends="sim", scene="pour", seed=0,
                 cancel=cancel, on_tick=stop_soon)
    assert result.status == "CANCELED"
    oracle = result.oracle
    assert oracle is not None and oracle["target"] == "cup"
    assert sorted(oracle["objects"]) == ["bowl", "cup"]
    assert [oracle["objects"][n]["target"] for n in ("bowl", "cup")] == ["bowl", "cup"]
    for verdict in (oracle, *oracle["objects"].values()):
        assert verdict["placed_ok"] is not True
        assert verdict["rests_on"] == "table"  # both still stand where they were laid out
