"""IK: accuracy on reachable poses, nearest branch from the seed, restarts, collision awareness."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.constants import NAMED_POSES

pytestmark = pytest.mark.sim


@pytest.fixture
def ik(robot):
    from frida_bt.backends.motion.ik import IKSolver

    return IKSolver(robot)


def test_ik_reaches_random_reachable_poses_within_tolerance(robot, ik, rng) -> None:
    seed = np.array(NAMED_POSES["table_stare"])
    solved = 0
    for _ in range(100):
        target = robot.fk(robot.random_configuration(rng))
        result = ik.solve(target, seed, rng=rng)
        if result.success:
            solved += 1
            reached = robot.fk(result.q)
            assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) <= 1e-4
            assert robot.limits.contains(result.q)
    assert solved >= 99  # the misses are poses whose only solutions sit within 0.1 rad of two limits


def test_ik_from_the_current_configuration_stays_on_its_branch(robot, ik, rng) -> None:
    # A base near -pi: a solver that wrapped or restarted could answer with joint1 near +pi.
    q_now = np.array([-3.0, -0.8, -1.0, 0.3, 1.0, 0.5])
    target = robot.fk(q_now)
    target[:3, 3] += [0.02, -0.01, 0.015]
    result = ik.solve(target, q_now, rng=rng)
    assert result.success and result.attempts == 1
    assert np.abs(result.q - q_now).max() < 0.2


def test_ik_is_deterministic_for_a_seed(robot, ik) -> None:
    target = robot.fk(np.array([1.0, 0.5, -2.0, 2.0, -1.0, 0.3]))
    seed = np.array(NAMED_POSES["table_stare"])
    a = ik.solve(target, seed, rng=np.random.default_rng(3))
    b = ik.solve(target, seed, rng=np.random.default_rng(3))
    assert a.success and a.attempts == b.attempts
    np.testing.assert_array_equal(a.q, b.q)


def test_ik_rejects_solutions_the_validity_check_refuses(robot, ik, rng) -> None:
    seed = np.array(NAMED_POSES["table_stare"])
    target = robot.fk(seed)

    def flipped_wrist(q: np.ndarray) -> bool:
        # Refuse the seed's own wrist: the answer must be the other wrist (j4 + pi, -j5, j6 + pi).
        return bool(abs((q[5] - seed[5] + np.pi) % (2 * np.pi) - np.pi) > 1.0)

    result = ik.solve(target, seed, rng=rng, valid=flipped_wrist)
    assert result.success and flipped_wrist(result.q) and result.attempts > 1
    assert np.linalg.norm(robot.fk(result.q)[:3, 3] - target[:3, 3]) <= 1e-4


def test_ik_reports_failure_for_a_pose_out_of_reach(robot, ik, rng) -> None:
    from frida_bt.backends.motion.ik import IKOptions

    target = np.eye(4)
    target[:3, 3] = [1.5, 0.0, 0.3]
    result = ik.solve(target, np.zeros(6), rng=rng, options=IKOptions(restarts=3))
    assert not result.success and result.attempts == 4
    assert result.position_error > 0.5


def test_collision_aware_ik_returns_a_free_solution(robot, ik, checker, rng) -> None:
    target = np.eye(4)
    target[:3, :3] = np.diag([1.0, -1.0, -1.0])  # grasp frame +z pointing down
    target[:3, 3] = [-0.15, -0.35, 0.12]
    result = ik.solve(target, np.array(NAMED_POSES["table_stare"]), rng=rng, valid=checker.valid)
    assert result.success and checker.valid(result.q)
