"""OMPL RRTConnect in joint space, checked by our collision checker.

OMPL 2.0.1 (nanobind) lets Python subclass ``MotionValidator``: every edge
OMPL wants checked comes to :meth:`CollisionChecker.motion_valid` as one
vectorised batch of states at ``resolution`` rad, instead of one Python
callback per state.  The state validity checker is used for samples only.

Determinism: OMPL seeds every planner and sampler from a process-wide seed
generator.  Reseeding it before each plan (from the injected generator) makes
each plan reproducible whatever ran before; OMPL logs an error line about
"changing seed" when it is reseeded, so that call runs with logging muted.  A plan also ends on a count of edge
checks (``planning_time`` x ``EDGE_CHECKS_PER_S``), not on the clock alone: a
query that fails on a quiet machine after 0.5 s would, on a loaded one, fail
after fewer samples, or one that succeeds late would fail, and the same seed
would give another trace.  No clock ends a plan at all, not even as a cap: a cap
that fires only on a busy machine still changes the outcome there.  The count
always moves, since RRTConnect checks an edge on every extension of its start
tree, so a plan is bounded by its budget.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from frida_bt.backends.motion.collision import CollisionChecker
from frida_bt.backends.motion.robot_model import JointLimits, RobotModel

EDGE_CHECKS_PER_S = 4000
"""Edge checks standing for one second of planning time: about what RRTConnect does per
second here (random 0.2-1 rad edges at 0.02 rad: 2,255 per second measured at load 13 on
2 cores, so a quiet machine does more and a budget ends sooner than the clock would)."""


@dataclass(frozen=True)
class PlanResult:
    """A raw joint-space path, or why there is none.

    Attributes:
        path: (M, 6) waypoints from start to goal, rad; empty on failure.
        success: an exact solution was found.
        planning_time: wall seconds spent in ``solve`` over all attempts.
        attempts: attempts made.
        status: OMPL's status text of the last attempt.
    """

    path: np.ndarray
    success: bool
    planning_time: float
    attempts: int
    status: str


class _EdgeValidator(ob.MotionValidator):
    """OMPL motion validator: the straight segment, checked as one batch."""

    def __init__(self, si: ob.SpaceInformation, checker: CollisionChecker, resolution: float) -> None:
        super().__init__(si)
        self.checker = checker
        self._resolution = resolution
        self.stride = 1
        """Check every ``stride``-th state of an edge (a coarse search, :meth:`OMPLPlanner.plan`)."""
        self.checks = 0
        """Edges checked since construction (the planning budget counts them)."""

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 - OMPL's name
        self.checks += 1
        return self.checker.motion_valid(_to_array(s1), _to_array(s2), self._resolution, self.stride)


class OMPLPlanner:
    """RRTConnect over the 6 arm joints within the planning limits.

    Args:
        robot: the arm model (bounds).
        checker: the collision checker of plans that do not bring their own (``plan(checker=...)``).
        resolution: edge-check resolution, rad (L2 in joint space).
        planner_range: RRTConnect's extend step, rad; 0 keeps OMPL's default (0.2 x extent, 2.6 rad
            here).  1.0 measured fewest states checked per tabletop query (539 vs 732 median) and
            shorter raw paths.
    """

    def __init__(self, robot: RobotModel, checker: CollisionChecker, *, resolution: float = 0.02,
                 planner_range: float = 1.0) -> None:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
        self.robot = robot
        self.checker = checker
        self.resolution = resolution
        self.planner_range = planner_range
        self.space = ob.RealVectorStateSpace(6)
        self._set_bounds(robot.limits)
        self._new_setup(checker)

    def _set_bounds(self, limits: JointLimits) -> None:
        bounds = ob.RealVectorBounds(6)
        for i in range(6):
            bounds.setLow(i, float(limits.lower[i]))
            bounds.setHigh(i, float(limits.upper[i]))
        self.space.setBounds(bounds)

    def _new_setup(self, checker: CollisionChecker) -> None:
        """A fresh SimpleSetup checked by ``checker``: reusing one draws an extra seed on its first
        solve, so the first plan would differ from later ones with the same seed."""
        self.setup = og.SimpleSetup(self.space)
        self.si = self.setup.getSpaceInformation()
        self.setup.setStateValidityChecker(lambda s: checker.valid(_to_array(s)))
        self.si.setStateValidityCheckingResolution(self.resolution / self.space.getMaximumExtent())
        self._validator = _EdgeValidator(self.si, checker, self.resolution)
        self.si.setMotionValidator(self._validator)

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray, *, rng: np.random.Generator,
             planning_time: float = 0.5, attempts: int = 1, limits: JointLimits | None = None,
             checker: CollisionChecker | None = None, stride: int = 1) -> PlanResult:
        """Plan from ``q_start`` to ``q_goal`` (rad); the first exact solution wins.

        Args:
            q_start: start configuration, assumed valid (the caller checks it).
            q_goal: goal configuration, assumed valid.
            rng: reseeds OMPL before every attempt, so plans repeat exactly.
            planning_time: seconds allowed per attempt.
            attempts: attempts before giving up (MoveIt's planning_attempts; run in turn).
            limits: the joint bounds to sample in (default: the planning limits); widened around a
                start beyond +-pi by the pipeline.
            checker: this query's collision checker (its allowed contacts); default the planner's.
            stride: check every ``stride``-th state of an edge (and its last): a coarse search
                whose path the caller checks again at stride 1 (:meth:`check_with_ompl`).

        Returns:
            The raw path (not simplified; checked only at ``stride``) or a failed result.
        """
        spent, status = 0.0, "not run"
        self._set_bounds(limits if limits is not None else self.robot.limits)
        for attempt in range(1, max(1, attempts) + 1):
            _reseed(int(rng.integers(1, 2**31 - 1)))
            self._new_setup(checker if checker is not None else self.checker)
            planner = og.RRTConnect(self.si)
            if self.planner_range > 0:
                planner.setRange(self.planner_range)
            self.setup.setPlanner(planner)
            self.setup.setStartAndGoalStates(self._state(q_start), self._state(q_goal))
            self._validator.stride = stride
            t0 = time.perf_counter()
            solved = self.setup.solve(self._termination(planning_time))
            spent += time.perf_counter() - t0
            status = solved.asString()
            if bool(solved) and self.setup.haveExactSolutionPath():
                states = self.setup.getSolutionPath().getStates()
                path = np.array([_to_array(s) for s in states])
                return PlanResult(path, True, spent, attempt, status)
        return PlanResult(np.zeros((0, 6)), False, spent, max(1, attempts), status)

    def _termination(self, planning_time: float) -> ob.PlannerTerminationCondition:
        """End on the edge-check budget alone (module docstring).

        Plain conditions: OMPL's solve(seconds) starts a checker thread for budgets of 1 s
        and more, and joining it cost up to its 10 ms polling period per plan.
        """
        budget = self._validator.checks + max(1, round(planning_time * EDGE_CHECKS_PER_S))
        return ob.PlannerTerminationCondition(lambda: self._validator.checks >= budget)

    def check_with_ompl(self, path: np.ndarray, checker: CollisionChecker | None = None) -> bool:
        """Return OMPL's ``PathGeometric.check()`` of ``path`` (every edge through ``checker``'s validator)."""
        if checker is not None and checker is not self._validator.checker:
            self._new_setup(checker)
        self._validator.stride = 1  # every state, whatever the search before it checked
        geometric = og.PathGeometric(self.si)
        for q in path:
            geometric.append(self._state(q))
        return bool(geometric.check())

    def _state(self, q: np.ndarray) -> ob.State:
        s = self.si.allocState()
        for i in range(6):
            s[i] = float(q[i])
        return s


def _to_array(s: ob.State) -> np.ndarray:
    return np.array([s[0], s[1], s[2], s[3], s[4], s[5]])


def _reseed(seed: int) -> None:
    """Reseed OMPL's seed generator; its 'changing seed' error line is expected, so mute it."""
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    try:
        ou.RNG.setSeed(seed)
    finally:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
