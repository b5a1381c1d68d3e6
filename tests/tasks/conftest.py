"""Helpers for the end-to-end task tests: run a tree file on a fresh sim world and keep the world.

``run_task`` builds the sim bundle itself (instead of ``backends='sim'``) so
that the world is still open after the run: tests read the arm's joints and
the oracle from ground truth, then close it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from frida_bt.constants import NAMED_POSES
from frida_bt.result import RunResult

TREES = Path(__file__).resolve().parents[2] / "trees"


@dataclass
class TaskRun:
    """A finished run and the world it ran in (still open)."""

    result: RunResult
    world: Any

    def arm_near(self, pose: str, tolerance: float = 0.05) -> bool:
        """Return whether the measured joints are within ``tolerance`` rad of named pose ``pose``."""
        q = np.asarray(self.world.arm.joints())
        return float(np.abs(q - np.asarray(NAMED_POSES[pose])).max()) <= tolerance


@pytest.fixture
def run_task() -> Iterator[Callable[..., TaskRun]]:
    """Return ``run(tree, seed=0, scene=None, inputs=None, **params) -> TaskRun``; worlds close at teardown."""
    from frida_bt.backends import make_backends
    from frida_bt.runtime import run

    worlds: list[Any] = []

    def go(tree: str, *, seed: int = 0, scene: str | None = None, inputs: dict[str, Any] | None = None,
           max_sim_time: float = 300.0, **params: Any) -> TaskRun:
        kwargs = make_backends("sim", seed=seed, scene=scene)
        worlds.append(kwargs["world"])
        result = run(str(TREES / tree), params, backends=kwargs, seed=seed, inputs=inputs, max_sim_time=max_sim_time)
        return TaskRun(result, kwargs["world"])

    yield go
    for world in worlds:
        world.close()
