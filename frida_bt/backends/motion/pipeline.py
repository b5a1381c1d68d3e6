"""From a goal to a validated, smoothed, timed joint path: the planning pipeline.

``PlannedMotion`` (planner.py) and the plan bench both call this, so the bench
measures exactly what a pick runs.  Steps for a joint-space goal:

1. the start state: if it is in collision only with the scene (the fingers
   resting on the table after a place), a nearby free state is sampled, as
   MoveIt's FixStartStateCollision adapter does; a self-collision fails;
2. the straight segment start -> goal, if free, is the plan (no sampling);
3. otherwise OMPL RRTConnect; its raw path is smoothed within a budget of
   collision checks (``smoothing_budget`` states).  Both look at every
   ``SEARCH_STRIDE``-th state of an edge only; the result is validated at
   every state with OMPL's ``PathGeometric.check()`` (every edge through the
   batched validator).  If that fails, the search runs again checking every
   state, and if its smoothed path still fails, its raw path is used.

Joints 1, 4 and 6 are planned within +-pi, widened to contain the start and the
goal (:func:`limits_around`, never beyond the URDF's +-2 pi): after a straight
line that crossed joint4 = pi the arm is at, say, 3.3 rad, and the plan leaves
from there, continuously, instead of from a clipped or wrapped copy of it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from frida_bt.backends.motion.collision import CollisionChecker
from frida_bt.backends.motion.ompl_planner import OMPLPlanner, PlanResult
from frida_bt.backends.motion.robot_model import limits_around
from frida_bt.backends.motion.smoothing import shortcut
from frida_bt.errors import BackendError
from frida_bt.types import Code, FailureKind

START_IN_COLLISION = (
    "start state in collision ({pairs}); free the arm first, or allow the contact with "
    "MotionOptions.allowed_contacts if it is the object being grasped"
)
GOAL_IN_COLLISION = "goal state in collision ({pairs}); pick another goal or allow the contact"

SEARCH_STRIDE = 4
"""RRTConnect and the shortcuts look at every 4th state of an edge (and its last); the path they
make is then checked at every state (OMPL's ``check()``), which adds only the states not seen yet.
Most edges a search checks are not in its path, so it checks a third fewer states in all (the plan
bench: 498 -> 314 a query; path p50 3.61 -> 3.66 rad).  A contact the coarse look let through fails
that check and the search runs again at every state (7 of the plan bench's 200 queries).  Stride 8
checked no fewer states (more searches ran twice); 2 saved less."""

NO_PLAN = (
    "RRTConnect found no path in {attempts} attempt(s) of {time:.2f} s ({status}); "
    "raise planning_time or planning_attempts, or clear the octomap if it hides the goal"
)


@dataclass(frozen=True)
class PlannedPath:
    """A path ready to time and execute, with what it cost.

    Attributes:
        path: (M, 6) waypoints, rad; path[0] is the (possibly nudged) start.
        raw: the planner's path before smoothing ((2, 6) for a straight segment).
        plan_time: seconds in the planner (0 when the straight segment was free).
        total_time: seconds for the whole pipeline.
        smoothed: the smoothed path passed validation (False: the raw path is used).
        straight: the straight segment was free.
    """

    path: np.ndarray
    raw: np.ndarray
    plan_time: float
    total_time: float
    smoothed: bool
    straight: bool


def plan_joint_path(planner: OMPLPlanner, checker: CollisionChecker, q_start: np.ndarray, q_goal: np.ndarray, *,
                    rng: np.random.Generator, planning_time: float, attempts: int,
                    smoothing_budget: int = 400) -> PlannedPath:
    """Run the pipeline for a joint goal, every state judged by ``checker`` (the query's allowed contacts).

    Raises:
        BackendError: PLANNING/COLLISION for a start or goal in collision, PLANNING/PLAN_FAILED
            when no path is found.
    """
    q_start, q_goal = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
    limits = limits_around(checker.robot, q_start, q_goal)
    with checker.within(limits):
        return _plan_within(planner, checker, q_start, q_goal, rng=rng, planning_time=planning_time,
                            attempts=attempts, smoothing_budget=smoothing_budget)


def _plan_within(planner: OMPLPlanner, checker: CollisionChecker, q_start: np.ndarray, q_goal: np.ndarray, *,
                 rng: np.random.Generator, planning_time: float, attempts: int,
                 smoothing_budget: int) -> PlannedPath:
    """The pipeline proper, with the checker's limits already set for this query."""
    t0 = time.perf_counter()
    res = planner.resolution
    start = fix_start(checker, q_start, rng)
    if not checker.valid(q_goal):
        raise BackendError(FailureKind.PLANNING, Code.COLLISION, GOAL_IN_COLLISION.format(pairs=_pairs(checker, q_goal)))
    prefix = [] if start is None else [np.asarray(q_start, dtype=float)]
    q0 = np.asarray(q_start, dtype=float) if start is None else start
    if checker.motion_valid(q0, q_goal, res):
        path = np.array([*prefix, q0, q_goal])
        return PlannedPath(path, path, 0.0, time.perf_counter() - t0, True, True)
    result, path, ok = _search(planner, checker, q0, q_goal, rng=rng, planning_time=planning_time,
                               attempts=attempts, smoothing_budget=smoothing_budget, stride=SEARCH_STRIDE)
    plan_time = result.planning_time
    if not ok:  # the coarse look let through a contact between its states: search again at every state
        result, path, ok = _search(planner, checker, q0, q_goal, rng=rng, planning_time=planning_time,
                                   attempts=attempts, smoothing_budget=smoothing_budget, stride=1)
        plan_time += result.planning_time
    full = np.vstack([*prefix, path]) if prefix else path
    return PlannedPath(full, result.path, plan_time, time.perf_counter() - t0, ok, False)


def _search(planner: OMPLPlanner, checker: CollisionChecker, q0: np.ndarray, q_goal: np.ndarray, *,
            rng: np.random.Generator, planning_time: float, attempts: int, smoothing_budget: int,
            stride: int) -> tuple[PlanResult, np.ndarray, bool]:
    """RRTConnect and shortcuts, their edges checked at ``stride``; the result checked at every state.

    Returns:
        ``(the planner's result, the path to use, the smoothed path passed the check)``; when it
        did not, the path is the raw one, which is checked at every state only at stride 1.

    Raises:
        BackendError: PLANNING/PLAN_FAILED when no path is found.
    """
    result = planner.plan(q0, q_goal, rng=rng, planning_time=planning_time, attempts=attempts,
                          limits=checker.limits, checker=checker, stride=stride)
    if not result.success:
        raise BackendError(FailureKind.PLANNING, Code.PLAN_FAILED, NO_PLAN.format(
            attempts=result.attempts, time=planning_time, status=result.status))
    smooth = shortcut(result.path, checker, rng=rng, resolution=planner.resolution,
                      check_budget=smoothing_budget, stride=stride)
    ok = planner.check_with_ompl(smooth, checker)
    return result, (smooth if ok else result.path), ok


def fix_start(checker: CollisionChecker, q: np.ndarray, rng: np.random.Generator,
              radius: float = 0.05, tries: int = 50) -> np.ndarray | None:
    """Return None when ``q`` is free, else a free state within ``radius`` rad (scene contacts only).

    Raises:
        BackendError: PLANNING/COLLISION when ``q`` self-collides or no free state is near.
    """
    if checker.valid(q):
        return None
    pairs = checker.collisions(q)
    robot_names = {g.name for g in checker.robot.geometry.geometryObjects}
    self_hit = any(a in robot_names and b in robot_names for a, b in pairs)
    if not self_hit:
        for scale in np.linspace(radius / 5, radius, 5):
            for _ in range(tries // 5):
                cand = checker.limits.clip(q + rng.uniform(-scale, scale, size=6))
                if checker.valid(cand):
                    return cand
    raise BackendError(FailureKind.PLANNING, Code.COLLISION, START_IN_COLLISION.format(pairs=_pairs(checker, q)))


def _pairs(checker: CollisionChecker, q: np.ndarray) -> str:
    pairs = checker.collisions(q)
    if not pairs:
        return "outside the joint limits"
    return ", ".join(f"{_short(a)} vs {_short(b)}" for a, b in pairs[:4])


def _short(name: str) -> str:
    return name[:-2] if name.endswith("_0") else name
