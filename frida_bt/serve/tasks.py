"""FRIDA's manipulation goals as tree runs: which tree, which params, which inputs.

This is the part of ``serve manipulation`` that speaks neither ROS nor
physics: a goal's fields (already read off the wire into plain values) become
a :class:`TreeCall`, and the server keeps the last pick's result for the next
place, as manipulation_core kept its PickResult.

* PICK (0): ``manipulation.yaml`` with ``task_type=pick``, holding the object
  for the PLACE that FRIDA's task_manager sends next (``then_place=true``:
  pick_to_place.yaml, as pick_and_place picks: top-down grasps first, held at
  the lift pose and raised 15 cm), because the joint move to nav_pose turns a
  held object in the hand and the place that follows then lays it down (5 of
  19 held bottles, seeds 0-19 in one process; none held this way).  ``scan_environment`` sweeps the
  camera into the occupancy map first, as the goal asks.  The ``pick_result``
  output is kept when the pick succeeded, and dropped when it failed (the hand
  is then empty and the arm in nav_pose, as FRIDA's failed pick reset it).
* PLACE (2): with a kept pick result, ``place.yaml`` with that result as its
  declared ``pick_result`` input -- the include that manipulation.yaml's place
  branch makes, with the caller's result instead of an assumed one -- looking
  for its point from where the object is held (``look_here``: the camera sees
  the table from the lift pose) before table_stare; without one,
  ``manipulation.yaml`` with ``task_type=place`` (an assumed top-down hold),
  looking from where it is only when the goal sets ``skip_initial_pose``.  A
  finished place, successful or not, forgets the kept result only when it
  succeeded (the object is still in the hand otherwise).  ``is_trash`` and
  ``forced_pose`` ask for places no tree makes: such a goal is refused, not
  run as a table place.
* POUR (3): ``manipulation.yaml`` with ``task_type=pour``.
* PICK_CLOSEST (1) raised in FRIDA's own server (an undefined name) and any
  other value is refused with a located failure, before any motion.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from frida_bt.types import Code, Failure, FailureKind, PickResult

PICK, PICK_CLOSEST, PLACE, POUR = 0, 1, 2, 3
"""FRIDA's ManipulationTask constants."""
TASK_NAMES = {PICK: "PICK", PICK_CLOSEST: "PICK_CLOSEST", PLACE: "PLACE", POUR: "POUR"}
HELD_FOR_PLACE = {"then_place": True}
"""How a served PICK holds its object: ready for the PLACE that follows (see the module doc)."""
SIDES = ("close", "front", "back", "left", "right")
"""The ``position`` values of FRIDA's ``close_by`` special request that place.yaml knows."""


@dataclass(frozen=True)
class Goal:
    """The fields of a ManipulationAction goal that frida_bt's trees use, as plain values."""

    task_type: int
    object_name: str = ""
    in_configuration: bool = False
    scan_environment: bool = False
    close_to: str = ""
    special_request: str = ""
    is_shelf: bool = False
    is_trash: bool = False
    forced_pose: bool = False
    """PlaceParams.forced_pose has a position (a frame alone is not a pose)."""
    skip_initial_pose: bool = False
    pour_object: str = ""
    bowl_name: str = ""
    object_already_grasped: bool = False


@dataclass(frozen=True)
class TreeCall:
    """One run of a tree: the file, its params and its declared inputs."""

    tree: Path
    params: dict[str, Any]
    inputs: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        """Return ``tree k=v ...`` for the server's log."""
        args = " ".join(f"{k}={v}" for k, v in self.params.items())
        extra = f" inputs={','.join(self.inputs)}" if self.inputs else ""
        return f"{self.tree.name} {args}{extra}".strip()


class UnsupportedGoal(Exception):
    """A goal the server refuses before running anything; carries the failure to report."""

    def __init__(self, failure: Failure) -> None:
        super().__init__(failure.message)
        self.failure = failure


def _refuse(message: str) -> UnsupportedGoal:
    return UnsupportedGoal(Failure(FailureKind.PRECONDITION, Code.MISSING_INPUT, message, "manipulation_action_server"))


def default_trees_dir() -> Path:
    """The project's ``trees/`` directory next to the package, else ``./trees``."""
    here = Path(__file__).resolve().parents[2] / "trees"
    return here if (here / "manipulation.yaml").exists() else Path("trees")


def place_side(special_request: str, close_to: str) -> tuple[str, str]:
    """Return (close_to, side) from PlaceParams' close_to and FRIDA's JSON special_request.

    ``{"request": "close_by", "object": NAME, "position": SIDE}`` places on SIDE of
    NAME; a request that is not JSON, or asks for something else, is ignored with
    the plain ``close_to`` kept (FRIDA's heatmap ignored what it did not know).
    """
    if not special_request.strip():
        return close_to, ""
    try:
        request = json.loads(special_request)
    except json.JSONDecodeError:
        return close_to, ""
    if not isinstance(request, dict) or request.get("request") != "close_by":
        return close_to, ""
    target = str(request.get("object") or close_to)
    side = str(request.get("position") or "close")
    return target, side if side in SIDES else "close"


def _refuse_unmade_places(goal: Goal) -> None:
    """Refuse a PLACE that asks for a place no tree makes (run as a table place, it would put the object elsewhere)."""
    if goal.is_trash:
        raise _refuse("PLACE with place_params.is_trash is not supported (no tree places into a trash bin);"
                      " send it without is_trash to place on the table")
    if goal.forced_pose:
        raise _refuse("PLACE with place_params.forced_pose is not supported (place.yaml finds its own place"
                      " points); send it with an empty forced_pose")


class TaskPlanner:
    """Turns goals into tree calls and keeps the last pick's result for the next place."""

    def __init__(self, trees_dir: Path | None = None) -> None:
        self.trees = Path(trees_dir) if trees_dir is not None else default_trees_dir()
        self.held: PickResult | None = None

    def call_for(self, goal: Goal) -> TreeCall:
        """Return the tree run for ``goal``.

        Raises:
            UnsupportedGoal: PICK_CLOSEST, an unknown task type, or a pick/pour without an object name.
        """
        manipulation = self.trees / "manipulation.yaml"
        if goal.task_type == PICK:
            if not goal.object_name:
                raise _refuse("PICK needs pick_params.object_name")
            params = {"task_type": "pick", "object": goal.object_name, **HELD_FOR_PLACE}
            if goal.scan_environment:
                params["scan_environment"] = True
            return TreeCall(manipulation, params)
        if goal.task_type == PLACE:
            _refuse_unmade_places(goal)
            close_to, side = place_side(goal.special_request, goal.close_to)
            params = {"prefer_closest": not goal.is_shelf, "close_to": close_to, "side": side}
            if self.held is not None:
                return TreeCall(self.trees / "place.yaml", {**params, "look_here": True}, {"pick_result": self.held})
            if goal.skip_initial_pose:
                params["look_here"] = True
            return TreeCall(manipulation, {"task_type": "place", **params})
        if goal.task_type == POUR:
            if not goal.pour_object:
                raise _refuse("POUR needs pour_params.object_name")
            params = {"task_type": "pour", "object": goal.pour_object,
                      "object_already_grasped": goal.object_already_grasped}
            if goal.bowl_name:
                params["bowl"] = goal.bowl_name
            return TreeCall(manipulation, params)
        if goal.task_type == PICK_CLOSEST:
            raise _refuse("PICK_CLOSEST is not supported (FRIDA's manipulation_core could not run it either);"
                          " send PICK with pick_params.object_name")
        raise _refuse(f"unknown task_type {goal.task_type}; known: "
                      + ", ".join(f"{v}={k}" for k, v in TASK_NAMES.items()))

    def finished(self, goal: Goal, ok: bool, outputs: dict[str, Any]) -> None:
        """Update the kept pick result after a goal's run."""
        if goal.task_type == PICK:
            result = outputs.get("pick_result")
            self.held = result if ok and isinstance(result, PickResult) else None
        elif goal.task_type == PLACE and ok:
            self.held = None
        elif goal.task_type == POUR and ok:
            self.held = None
