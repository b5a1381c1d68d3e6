"""A stand-in for the loader's TreeRoot and tiny backends, so the runtime is tested on its own.

The stand-in has exactly the TreeRoot API the runtime uses: ``namespace``,
``outputs()``, ``last_failure()``, ``set_inputs()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import py_trees
import pytest

from frida_bt.backends.jobs import StepJob, failed
from frida_bt.behaviours.base import Action, Port, param
from frida_bt.blackboard.access import absolute
from frida_bt.blackboard.keys import LAST_FAILURE, Key
from frida_bt.clock import SimClock
from frida_bt.types import FailureKind

COUNT = Key("count", int, doc="test output")
NS = "/frida/test_1"


class FakeMotion:
    """Records what the runtime and leaves did to it; a move lasts ``ticks`` polls."""

    def __init__(self) -> None:
        self.log: list[str] = []

    def move_joints(self, target: Any, options: Any) -> StepJob:
        left = [int(target)]

        def step() -> Any:
            left[0] -= 1
            return left[0] if left[0] <= 0 else StepJob.PENDING

        self.log.append(f"move {target}")
        return StepJob(f"move_{target}", step, on_cancel=lambda: self.log.append(f"cancel {target}"))

    def stop(self) -> None:
        self.log.append("stop")


@dataclass(frozen=True)
class MoveParams:
    ticks: int = param(1, doc="polls until done")
    fail: str = param("", doc="fail at once with this code")


class Move(Action):
    """A leaf that moves for ``ticks`` polls and writes how many moves it made."""

    Params = MoveParams
    outputs = (Port("count", COUNT),)
    needs = ("motion",)

    def start(self) -> Any:
        if self.params.fail:
            return failed("move", FailureKind.PLANNING, self.params.fail, "told to fail")
        return self.backends.motion.move_joints(self.params.ticks, None)

    def finish(self, value: Any) -> None:
        self.ports.set("count", self.params.ticks)


class StandInRoot(py_trees.composites.Sequence):
    """Just what the runtime needs of ``frida_bt.trees.TreeRoot``."""

    def __init__(self, name: str, children: list[py_trees.behaviour.Behaviour], namespace: str = NS,
                 outputs: tuple[str, ...] = ("count",)) -> None:
        super().__init__(name=name, memory=True, children=children)
        self.namespace = namespace
        self._outputs = outputs
        self._bb = py_trees.blackboard.Client(name=f"{name}_io")
        for key in (*outputs, LAST_FAILURE.name):
            self._bb.register_key(absolute(namespace, key), access=py_trees.common.Access.WRITE)

    def outputs(self) -> dict[str, Any]:
        out = {}
        for key in self._outputs:
            full = absolute(self.namespace, key)
            if self._bb.exists(full):
                out[key] = self._bb.get(full)
        return out

    def last_failure(self) -> Any:
        full = absolute(self.namespace, LAST_FAILURE.name)
        return self._bb.get(full) if self._bb.exists(full) else None

    def set_inputs(self, inputs: dict[str, Any]) -> None:
        for key, value in inputs.items():
            self._bb.register_key(absolute(self.namespace, key), access=py_trees.common.Access.WRITE)
            self._bb.set(absolute(self.namespace, key), value)


def _make_tree(*moves: dict[str, Any]) -> StandInRoot:
    leaves = [Move("move" if i == 0 else f"move_{i + 1}", MoveParams(**m), namespace=NS) for i, m in enumerate(moves)]
    return StandInRoot("task", leaves)


@pytest.fixture
def motion() -> FakeMotion:
    return FakeMotion()


@pytest.fixture
def backends(motion: FakeMotion) -> dict[str, Any]:
    return {"motion": motion, "clock": SimClock()}


@pytest.fixture
def make_tree() -> Any:
    """``make_tree(*moves)``: a sequence 'task' of Move leaves named move, move_2, ... (kwargs of MoveParams)."""
    return _make_tree
