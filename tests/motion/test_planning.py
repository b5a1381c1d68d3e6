"""Planning, smoothing, timing and cartesian lines, without physics."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.constants import NAMED_POSES
from frida_bt.errors import BackendError
from frida_bt.types import Code, Pose

pytestmark = pytest.mark.sim

DOWN = (1.0, 0.0, 0.0, 0.0)


@pytest.fixture
def planner(robot, checker):
    from frida_bt.backends.motion.ompl_planner import OMPLPlanner

    return OMPLPlanner(robot, checker, resolution=0.02)


def _queries(robot, checker, rng, n):
    from frida_bt.backends.motion.ik import IKSolver
    from frida_bt.bench.plan import make_queries

    return make_queries(robot, IKSolver(robot), checker, rng, n)


def test_plans_stay_collision_free_when_rechecked_densely(robot, checker, planner, rng) -> None:
    from frida_bt.backends.motion.pipeline import plan_joint_path

    for q0, q1 in _queries(robot, checker, rng, 8):
        assert not checker.motion_valid(q0, q1, 0.02)  # the straight line is blocked
        res = plan_joint_path(planner, checker, q0, q1, rng=rng, planning_time=2.0, attempts=2)
        np.testing.assert_array_equal(res.path[0], q0)
        np.testing.assert_array_equal(res.path[-1], q1)
        assert checker.path_valid(res.path, 0.002)  # 10x finer than planning checked
        assert planner.check_with_ompl(res.path)


def test_planning_repeats_exactly_for_a_seed(robot, checker, planner) -> None:
    from frida_bt.backends.motion.pipeline import plan_joint_path

    q0, q1 = _queries(robot, checker, np.random.default_rng(3), 1)[0]
    a = plan_joint_path(planner, checker, q0, q1, rng=np.random.default_rng(5), planning_time=2.0, attempts=1)
    b = plan_joint_path(planner, checker, q0, q1, rng=np.random.default_rng(5), planning_time=2.0, attempts=1)
    np.testing.assert_array_equal(a.raw, b.raw)
    np.testing.assert_array_equal(a.path, b.path)


def test_a_free_straight_segment_is_the_plan(checker, planner, rng) -> None:
    from frida_bt.backends.motion.pipeline import plan_joint_path

    q0, q1 = np.array(NAMED_POSES["table_stare"]), np.array(NAMED_POSES["front_stare"])
    res = plan_joint_path(planner, checker, q0, q1, rng=rng, planning_time=1.0, attempts=1)
    assert res.straight and len(res.path) == 2 and res.plan_time == 0.0


def test_goal_in_collision_fails_with_the_pair(checker, planner, rng) -> None:
    from frida_bt.backends.motion.pipeline import plan_joint_path

    down = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(BackendError) as err:
        plan_joint_path(planner, checker, np.array(NAMED_POSES["table_stare"]), down, rng=rng,
                        planning_time=1.0, attempts=1)
    assert err.value.failure.code == Code.COLLISION
    assert "goal state in collision (" in err.value.failure.message and "vs table" in err.value.failure.message


def test_start_touching_the_table_is_nudged_free(robot, checker, planner, rng) -> None:
    from frida_bt.backends.motion.pipeline import fix_start

    from frida_bt.backends.motion.ik import IKSolver

    # Pad centre at the table top: the fingers touch it, as after a place before lifting.
    touch = Pose((0.3, -0.3, 0.0), DOWN).matrix()

    def only_table(q: np.ndarray) -> bool:
        pairs = checker.collisions(q)
        return bool(pairs) and all("table" in pair for pair in pairs)

    q = IKSolver(robot).solve(touch, np.array(NAMED_POSES["table_stare"]), rng=rng, valid=only_table).q
    assert only_table(q)
    free = fix_start(checker, q, rng)
    assert free is not None and checker.valid(free) and np.abs(free - q).max() <= 0.05


def test_timed_trajectory_respects_limits_and_stays_on_segments(robot, checker, planner, rng) -> None:
    from frida_bt.backends.motion.pipeline import plan_joint_path
    from frida_bt.backends.motion.ruckig_timing import TimingLimits, time_joint_path

    q0, q1 = _queries(robot, checker, rng, 1)[0]
    path = plan_joint_path(planner, checker, q0, q1, rng=rng, planning_time=2.0, attempts=2).path
    limits = TimingLimits.scaled(robot, 0.5, 0.5)
    traj = time_joint_path(robot, path, limits, dt=0.005)
    assert np.all(np.diff(traj.times) > 0)
    np.testing.assert_allclose(traj.positions[-1], path[-1], atol=1e-9)
    assert np.all(np.abs(traj.velocities) <= limits.velocity + 1e-6)
    acc = np.diff(traj.velocities, axis=0) / np.diff(traj.times)[:, None]
    assert np.all(np.abs(acc) <= limits.acceleration * 1.05)
    tcp = np.array([robot.fk(q)[:3, 3] for q in traj.positions])
    speed = np.linalg.norm(np.diff(tcp, axis=0), axis=1) / np.diff(traj.times)
    assert speed.max() <= limits.tcp_velocity * 1.02
    assert checker.path_valid(traj.positions, 0.005)  # Phase sync: every sample on a checked segment


def test_cartesian_line_keeps_the_tcp_on_the_line(robot, checker, rng) -> None:
    from frida_bt.backends.motion.cartesian import cartesian_path
    from frida_bt.backends.motion.ik import IKSolver
    from frida_bt.backends.motion.ruckig_timing import TimingLimits, time_dense_path

    ik = IKSolver(robot)
    above = Pose((-0.2, -0.35, 0.25), DOWN).matrix()
    q = ik.solve(above, np.array(NAMED_POSES["table_stare"]), rng=rng, valid=checker.valid).q
    below = Pose((-0.2, -0.35, 0.10), DOWN).matrix()
    line = cartesian_path(ik, checker, q, below, rng=rng, target_link="gripper_grasp_frame")
    assert line.fraction == 1.0 and line.reason == ""
    traj = time_dense_path(robot, line.path, TimingLimits.scaled(robot, 0.5, 0.5), dt=0.01)
    tcp = np.array([robot.fk(p)[:3, 3] for p in traj.positions])
    off_line = np.linalg.norm(tcp[:, :2] - [-0.2, -0.35], axis=1)
    assert off_line.max() < 1e-3
    assert tcp[-1, 2] == pytest.approx(0.10, abs=2e-4)
    speed = np.linalg.norm(np.diff(tcp, axis=0), axis=1) / np.diff(traj.times)
    assert speed.max() <= 0.5 * 1.05  # PICK_VELOCITY


def test_cartesian_line_into_the_table_stops_with_a_fraction(robot, checker, rng) -> None:
    from frida_bt.backends.motion.cartesian import cartesian_path
    from frida_bt.backends.motion.ik import IKSolver

    ik = IKSolver(robot)
    q = ik.solve(Pose((-0.2, -0.35, 0.20), DOWN).matrix(), np.array(NAMED_POSES["table_stare"]), rng=rng,
                 valid=checker.valid).q
    line = cartesian_path(ik, checker, q, Pose((-0.2, -0.35, -0.05), DOWN).matrix(), rng=rng,
                          target_link="gripper_grasp_frame")
    assert 0.5 < line.fraction < 0.95 and line.reason.startswith("collision at")
    assert checker.path_valid(line.path, 0.005)


def test_a_failing_plan_ends_on_its_check_budget_not_on_a_slow_clock(robot, checker, planner, rng,
                                                                     monkeypatch) -> None:
    import time

    from frida_bt.backends.motion import ompl_planner

    def blocked_and_slow(qa, qb, resolution, stride=1):  # every edge collides, and each check takes 0.5 ms
        time.sleep(0.0005)
        return False

    monkeypatch.setattr(checker, "motion_valid", blocked_and_slow)
    q0 = np.array(NAMED_POSES["table_stare"])
    result = planner.plan(q0, q0 + 0.5, rng=rng, planning_time=0.02)
    assert not result.success
    # 80 checks take >= 40 ms: a clock of 20 ms would have stopped near 40 checks.
    assert planner._validator.checks == round(0.02 * ompl_planner.EDGE_CHECKS_PER_S)
    assert result.planning_time >= 0.04


def test_a_coarse_path_failing_the_full_check_is_searched_again_at_every_state(robot, checker, planner, rng,
                                                                               monkeypatch) -> None:
    from frida_bt.backends.motion import collision
    from frida_bt.backends.motion.pipeline import SEARCH_STRIDE, plan_joint_path

    # A blind coarse look (no state checked below stride 1): the first search goes through the wall.
    monkeypatch.setattr(collision, "_strided_count", lambda n, stride: n if stride == 1 else 0)
    strides = []
    plan = planner.plan
    monkeypatch.setattr(planner, "plan", lambda *a, **k: strides.append(k["stride"]) or plan(*a, **k))
    q0, q1 = _queries(robot, checker, rng, 1)[0]
    res = plan_joint_path(planner, checker, q0, q1, rng=rng, planning_time=2.0, attempts=2)
    assert strides == [SEARCH_STRIDE, 1]
    np.testing.assert_array_equal(res.path[0], q0)
    np.testing.assert_array_equal(res.path[-1], q1)
    assert checker.path_valid(res.path, 0.002)
