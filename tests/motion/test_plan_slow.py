"""Bench-sized planning check: every output of 100 tabletop queries is valid at 0.002 rad."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_hundred_tabletop_plans_are_valid_on_the_true_boxes_at_a_tenth_of_the_resolution(robot) -> None:
    from frida_bt.backends.motion.collision import CollisionChecker
    from frida_bt.backends.motion.ik import IKSolver
    from frida_bt.backends.motion.ompl_planner import OMPLPlanner
    from frida_bt.backends.motion.pipeline import plan_joint_path
    from frida_bt.backends.motion.scene import PlanningScene
    from frida_bt.bench.plan import make_queries, tabletop_objects

    padded, truth = PlanningScene(padding=0.005), PlanningScene(padding=0.0)
    padded.add(tabletop_objects())
    truth.add(tabletop_objects())
    checker, judge = CollisionChecker(robot, padded), CollisionChecker(robot, truth)
    rng = np.random.default_rng(2024)
    planner = OMPLPlanner(robot, checker)
    for q0, q1 in make_queries(robot, IKSolver(robot), checker, rng, 100):
        res = plan_joint_path(planner, checker, q0, q1, rng=rng, planning_time=2.0, attempts=3)
        assert judge.path_valid(res.path, 0.002)
