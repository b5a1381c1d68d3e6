"""Golden tick-by-tick traces of pick, place and pour on the fakes: the success path and each fallback.

Each case also asserts, from its own trace, that the branch it is named after was taken, so a golden
can never silently capture the wrong path.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from frida_bt.backends import make_backends
from frida_bt.runtime import run

TREES = Path(__file__).resolve().parents[2] / "trees"

PICK_CASES = [
    # name, params, fake script, expected status, node that must have run (or a failure code)
    ("success", {"object": "bottle"}, None, "SUCCESS", "frontal_grasps"),
    ("find_object_retry", {"object": "bottle"}, "detect=miss,ok", "SUCCESS", "find_object"),
    ("top_config", {"object": "bottle"}, "grasps=miss,ok", "SUCCESS", "top_grasps"),
    ("next_candidate", {"object": "bottle"}, "close=slip,ok", "SUCCESS", "back_off"),
    ("slipped_after_lift", {"object": "bottle"}, "state=ok,slip,ok", "SUCCESS", "back_off"),
    ("gives_up", {"object": "bottle"}, "detect=miss", "FAILURE", "on_failure"),
    # one candidate per config, both close on nothing: the second look re-perceives and its grasp holds
    ("re_perceive", {"object": "bottle", "max_grasps": 1}, "close=slip*2,ok", "SUCCESS", "second_look"),
    # the first pre-grasp is blocked by a collision: the stale candidates are skipped, the object looked at again
    ("disturbed", {"object": "bottle"}, "move_to_pose=fail:COLLISION,ok", "SUCCESS", "second_look"),
    ("cutlery", {"object": "fork"}, None, "SUCCESS", "cutlery"),
]


@pytest.mark.parametrize("name,params,script,status,branch", PICK_CASES, ids=[c[0] for c in PICK_CASES])
def test_pick_trace(name: str, params: dict[str, Any], script: str | None, status: str, branch: str,
                    tree_trace_snapshot: Callable[..., Any]) -> None:
    traced = tree_trace_snapshot(TREES / "pick.yaml", params, inject=script, name=name)
    assert traced.status == status, traced.result.failure
    assert traced.ticked(branch)


def _picked(script: str | None) -> tuple[dict[str, Any], Any]:
    """Fakes that have just picked the bottle, and the pick result: where place starts."""
    backends = make_backends("fake", seed=0, inject=script)
    picked = run(TREES / "pick.yaml", {"object": "bottle"}, backends=backends)
    assert picked.ok, picked.failure
    return backends, picked.outputs["pick_result"]


PLACE_CASES = [
    ("success", {}, None, "SUCCESS", "above_place"),
    ("close_to_retry", {"close_to": "cup", "side": "left"}, "detect=ok,miss,ok", "SUCCESS", "find_close_to"),
    ("no_place_point", {}, "place_points=miss", "FAILURE", "heatmap_place"),
]


@pytest.mark.parametrize("name,params,script,status,branch", PLACE_CASES, ids=[c[0] for c in PLACE_CASES])
def test_place_trace(name: str, params: dict[str, Any], script: str | None, status: str, branch: str,
                     tree_trace_snapshot: Callable[..., Any]) -> None:
    backends, pick_result = _picked(script)
    traced = tree_trace_snapshot(TREES / "place.yaml", params, backend=backends, name=name,
                                 inputs={"pick_result": pick_result})
    assert traced.status == status, traced.result.failure
    assert traced.ticked(branch)


POUR_CASES = [
    ("success", {"object": "bottle"}, None, "SUCCESS", "pour"),
    ("already_held", {"object": "bottle", "object_already_grasped": True}, None, "SUCCESS", "already_held"),
    ("bowl_retry", {"object": "bottle"}, "detect=miss,ok", "SUCCESS", "find_bowl"),
    ("no_bowl", {"object": "bottle"}, "detect=miss*3", "FAILURE", "find_bowl"),
]


@pytest.mark.parametrize("name,params,script,status,branch", POUR_CASES, ids=[c[0] for c in POUR_CASES])
def test_pour_trace(name: str, params: dict[str, Any], script: str | None, status: str, branch: str,
                    tree_trace_snapshot: Callable[..., Any]) -> None:
    # pouring from an already held container needs one in the fingers: pick it first (the pour checks it is
    # still held afterwards)
    backend = _picked(script)[0] if params.get("object_already_grasped") else "fake"
    traced = tree_trace_snapshot(TREES / "pour.yaml", params, backend=backend, inject=script, name=name)
    assert traced.status == status, traced.result.failure
    assert traced.ticked(branch)


@pytest.mark.parametrize("direction", [np.inf, -np.inf], ids=["up", "down"])
def test_a_one_ulp_change_of_the_scene_gives_the_same_golden(direction: float, tree_trace_snapshot: Callable[..., Any],
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    # Another CPU or numpy moves floats by an ulp or so; the golden must not see it (timeline.GOLDEN_DIGITS).
    from frida_bt.backends.fake import world

    nudged = tuple(replace(o, centroid=tuple(float(np.nextafter(c, direction)) for c in o.centroid))
                   for o in world.DEFAULT_OBJECTS)
    assert nudged != world.DEFAULT_OBJECTS
    monkeypatch.setattr(world, "DEFAULT_OBJECTS", nudged)
    traced = tree_trace_snapshot(TREES / "pick.yaml", {"object": "bottle"}, name="success")
    assert traced.status == "SUCCESS"
