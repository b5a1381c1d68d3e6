"""Small registered leaves and fixtures for the tree-language tests.

They are registered under ``t_*`` names so they never collide with the
project's behaviours, and they run without any backend:

* ``t_probe`` writes ``t_target``; its Params exercise required, range and choices;
* ``t_plan`` reads ``t_target`` and writes the tuple ``t_cands``;
* ``t_use`` reads one ``t_cand`` (a try_each item) and commands the arm;
* ``t_refine`` reads and writes the same port ``target``;
* ``t_arm`` / ``t_grip`` command the arm / the gripper;
* ``t_script`` returns scripted statuses tick by tick (S, F, R), across activations;
* ``t_check`` is a Condition that reads an optional input.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest
from py_trees.common import Status

from frida_bt.behaviours.base import BEHAVIOURS, Condition, Leaf, Port, param
from frida_bt.blackboard.keys import Key
from frida_bt.types import Code, Failure, FailureKind, Point

T_TARGET = Key("t_target", Point, doc="test: a probed point")
T_CANDS = Key("t_cands", Point, many=True, doc="test: ranked candidates")
T_CAND = Key("t_cand", Point, doc="test: the candidate being tried")
T_OTHER = Key("t_other", str, doc="test: a key of another type")

_STATUS = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}


@dataclass(frozen=True)
class ProbeParams:
    label: str = param(doc="what to probe")
    attempts: int = param(1, min=1, max=5, doc="tries")
    mode: str = param("top", choices=("top", "side"))
    offset: float = param(0.0, doc="metres")
    labels: tuple[str, ...] = param((), doc="more labels")
    weights: tuple[float, ...] = param((), min=0.0, doc="non-negative")


class Scripted(Leaf):
    """Returns the next scripted status each tick; records its activations."""

    @dataclass(frozen=True)
    class Params:
        ticks: tuple[str, ...] = param((), doc="statuses, one per tick: S, F, R; then `eventually`")
        eventually: str = param("S", choices=("S", "F", "R"))

        def __post_init__(self) -> None:
            bad = [t for t in self.ticks if t not in _STATUS]
            if bad:
                raise ValueError(f"ticks must be S, F or R, got {bad}")

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.queue = list(self.params.ticks)
        self.log: list[str] = []

    def initialise(self) -> None:
        self.log.append("init")

    def update(self) -> Status:
        status = _STATUS[self.queue.pop(0) if self.queue else self.params.eventually]
        self.on_status(status)
        if status is Status.FAILURE:
            return self.fail(Failure(FailureKind.EXECUTION, Code.INJECTED, f"{self.name} scripted failure"))
        return status

    def on_status(self, status: Status) -> None:
        """Hook for leaves that write outputs on success."""

    def terminate(self, new_status: Status) -> None:
        self.log.append(f"term:{new_status.name}")


class Probe(Leaf):
    Params = ProbeParams
    outputs = (Port("target", T_TARGET),)
    resources = frozenset({"camera"})

    def update(self) -> Status:
        self.ports.set("target", Point((0.1, 0.2, 0.3)))
        return Status.SUCCESS


class Plan(Scripted):
    inputs = (Port("target", T_TARGET),)
    outputs = (Port("cands", T_CANDS),)

    def on_status(self, status: Status) -> None:
        if status is Status.SUCCESS:
            self.ports.set("cands", tuple(Point((float(i), 0.0, 0.0)) for i in range(4)))


class Use(Scripted):
    inputs = (Port("cand", T_CAND),)
    resources = frozenset({"arm"})

    def on_status(self, status: Status) -> None:
        self.seen = getattr(self, "seen", []) + [self.ports.get("cand").xyz[0]]


class Refine(Scripted):
    """Reads and rewrites the same port (like lift's ee_target)."""

    inputs = (Port("target", T_TARGET),)
    outputs = (Port("target", T_TARGET),)


class Arm(Scripted):
    resources = frozenset({"arm"})


class Grip(Scripted):
    resources = frozenset({"gripper"})


class Other(Scripted):
    outputs = (Port("out", T_OTHER),)


class Check(Condition):
    inputs = (Port("maybe", T_TARGET, required=False),)

    def check(self) -> Failure | None:
        return None


for _name, _cls in {"t_probe": Probe, "t_plan": Plan, "t_use": Use, "t_arm": Arm, "t_grip": Grip,
                    "t_script": Scripted, "t_refine": Refine, "t_other": Other, "t_check": Check}.items():
    if _name not in BEHAVIOURS:
        BEHAVIOURS.add(_name, _cls)


@pytest.fixture
def write(tmp_path: Path) -> Callable[..., Path]:
    """Return ``write(text, name='t.yaml')``: a tree file under tmp_path (text used verbatim)."""

    def make(text: str, name: str = "t.yaml") -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        return path

    return make
