"""Fixtures for the motion tests: one arm model per session, a tabletop scene, a checker.

The model takes ~0.5 s to load and its sphere cover is cached on it, so it is
session-scoped; scenes and checkers are cheap and fresh per test.
"""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.types import CollisionObject, Pose


@pytest.fixture(scope="session")
def robot():
    """The xArm6 model built from the sim's URDF."""
    from frida_bt.backends.motion.robot_model import RobotModel

    return RobotModel.load()


def table_objects() -> list[CollisionObject]:
    """The sim's default table top (z = 0) and two obstacles on it."""
    return [
        CollisionObject("table", "box", Pose((0.0, -0.535, -0.025)), (1.2, 0.83, 0.05)),
        CollisionObject("wall", "box", Pose((0.0, -0.45, 0.15)), (0.04, 0.30, 0.30)),
        CollisionObject("can", "cylinder", Pose((0.2, -0.4, 0.061)), (0.033, 0.122)),
    ]


@pytest.fixture
def scene():
    """A planning scene holding :func:`table_objects`."""
    from frida_bt.backends.motion.scene import PlanningScene

    s = PlanningScene()
    s.add(table_objects())
    return s


@pytest.fixture
def checker(robot, scene):
    """A collision checker over ``scene`` (no contacts allowed)."""
    from frida_bt.backends.motion.collision import CollisionChecker

    c = CollisionChecker(robot, scene)
    return c


@pytest.fixture
def rng() -> np.random.Generator:
    """A fixed-seed generator."""
    return np.random.default_rng(7)
