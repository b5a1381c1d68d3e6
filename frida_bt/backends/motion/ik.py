"""Inverse kinematics: damped least squares on SE(3), within the joint limits.

Used by the planner (pose goals), the cartesian mover (IK along a line) and the
IK bench.  The solver is FRIDA's "nearest IK" idea made the default: the first
attempt starts from the current configuration, so the answer is the nearby
branch and the base does not wrap a full turn; only when that fails does it
restart from random configurations drawn from an injected generator.

Each attempt iterates ``q <- q + dq`` with ``dq = -J^T (J J^T + lambda I)^-1 e``,
where ``e = log6(oMf^-1 * target)`` is the error in the frame itself (LOCAL)
and ``J = -Jlog6 * J_local`` (pinocchio's recipe).  The damping grows with the
error (Levenberg-Marquardt style) so steps stay sane far from the goal and the
convergence is quadratic close to it.  An attempt is abandoned early when it
stops making progress, which keeps the cost of a bad seed small.  Joints 1, 4
and 6 are periodic and wrapped into +-pi; the others are clipped (joint 3's
lower limit of -3.93 rad is below -pi and must never be wrapped).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from frida_bt.backends.motion.robot_model import GRASP_FRAME, RobotModel

_PERIODIC = np.array([True, False, False, True, False, True])


@dataclass(frozen=True)
class IKOptions:
    """Tuning of :class:`IKSolver`.

    Attributes:
        tolerance_position: accepted position error, metres.
        tolerance_orientation: accepted rotation error, rad.
        max_iterations: iterations per attempt.
        restarts: random restarts after the seeded attempt.
        damping: base damping lambda (added to the error-scaled term).
        max_step: largest joint change per iteration, rad.
        stall_iterations: abandon an attempt whose error has not halved in this many iterations.
    """

    tolerance_position: float = 1e-4
    tolerance_orientation: float = 1e-3
    max_iterations: int = 100
    restarts: int = 30
    damping: float = 1e-6
    max_step: float = 0.6
    stall_iterations: int = 12


@dataclass(frozen=True)
class IKResult:
    """An IK answer: the configuration, whether it is a solution, and what it cost.

    Attributes:
        q: joint configuration, rad (the best found, even when not a success).
        success: within tolerances, limits and (if given) the validity check.
        position_error: metres.
        orientation_error: rad.
        iterations: total iterations over all attempts.
        attempts: attempts made (1 = the seed worked).
    """

    q: np.ndarray
    success: bool
    position_error: float
    orientation_error: float
    iterations: int
    attempts: int


class IKSolver:
    """Damped-least-squares IK over a :class:`RobotModel`, seeded near the current state."""

    def __init__(self, robot: RobotModel, options: IKOptions | None = None) -> None:
        self.robot = robot
        self.options = options or IKOptions()
        self._lo = robot.limits.lower
        self._hi = robot.limits.upper

    def solve(
        self,
        target: np.ndarray | pin.SE3,
        seed: np.ndarray,
        *,
        rng: np.random.Generator,
        target_link: str = GRASP_FRAME,
        valid: Callable[[np.ndarray], bool] | None = None,
        options: IKOptions | None = None,
    ) -> IKResult:
        """Find joints that put ``target_link`` at ``target``.

        Args:
            target: 4x4 pose (or SE3) link_base <- target_link, metres.
            seed: configuration of the first attempt (the current one), rad.
            rng: source of the restart configurations.
            target_link: 'gripper_grasp_frame' or 'link_eef'.
            valid: optional predicate (collision check) a solution must pass.
            options: per-call override of the solver options.

        Returns:
            The first solution found, or the best failed attempt with ``success=False``.
        """
        opts = options or self.options
        goal = target if isinstance(target, pin.SE3) else pin.SE3(np.asarray(target, dtype=float))
        fid = self.robot.frame_id(target_link)
        best: tuple[float, np.ndarray, float, float] | None = None
        iterations = 0
        for attempt in range(opts.restarts + 1):
            q0 = self._wrap(np.asarray(seed, dtype=float).copy()) if attempt == 0 else self.robot.random_configuration(rng)
            q, ep, eo, its = self._attempt(goal, q0, fid, opts)
            iterations += its
            converged = ep <= opts.tolerance_position and eo <= opts.tolerance_orientation
            if converged and (valid is None or valid(q)):
                return IKResult(q, True, ep, eo, iterations, attempt + 1)
            score = ep + 0.1 * eo
            if best is None or score < best[0]:
                best = (score, q, ep, eo)
        assert best is not None
        return IKResult(best[1], False, best[2], best[3], iterations, opts.restarts + 1)

    def _attempt(self, goal: pin.SE3, q: np.ndarray, fid: int, opts: IKOptions) -> tuple[np.ndarray, float, float, int]:
        """Run one DLS descent from ``q``; return (q, pos err m, rot err rad, iterations)."""
        model, data = self.robot.model, self.robot.data
        best_norm, best_at = np.inf, 0
        ep = eo = np.inf
        for it in range(opts.max_iterations):
            pin.forwardKinematics(model, data, q)
            current = pin.updateFramePlacement(model, data, fid)
            err_se3 = current.actInv(goal)
            err = pin.log6(err_se3).vector
            ep, eo = float(np.linalg.norm(err_se3.translation)), float(np.linalg.norm(err[3:]))
            if ep <= opts.tolerance_position and eo <= opts.tolerance_orientation:
                return q, ep, eo, it
            norm = float(err @ err)
            if norm < 0.25 * best_norm:
                best_norm, best_at = norm, it
            elif it - best_at > opts.stall_iterations:
                break  # no longer converging: a fresh seed is cheaper than grinding on
            jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            jac = pin.Jlog6(err_se3) @ jac
            lam = opts.damping + 1e-3 * norm
            dq = jac.T @ np.linalg.solve(jac @ jac.T + lam * np.eye(6), err)
            step = float(np.abs(dq).max())
            if step > opts.max_step:
                dq *= opts.max_step / step
            q = self._wrap(q + dq)
        return q, ep, eo, opts.max_iterations

    def _wrap(self, q: np.ndarray) -> np.ndarray:
        """Wrap the periodic joints into +-pi and clip the others into their limits."""
        q = np.where(_PERIODIC, (q + np.pi) % (2 * np.pi) - np.pi, q)
        return np.clip(q, self._lo, self._hi)
