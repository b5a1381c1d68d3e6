"""Straight-line TCP moves (approach, descent, lift): IK along the line, MoveIt-style fraction.

FRIDA's ``planner_id == "cartesian"`` called MoveIt's GetCartesianPath with a
5 cm step and accepted >= 80 % of the line.  Here the line is cut into 5 mm
steps (position interpolated linearly, orientation by slerp); each step is
solved by IK seeded with the previous solution and no random restarts, so the
arm stays on one branch; a step is rejected when a joint jumps (a branch flip
or a singularity) or when the joint segment to it is in collision.  The path
stops at the first rejected step and reports the fraction reached.

IK answers within +-pi; each answer is unwrapped to the 2 pi equivalent nearest
the previous waypoint (:func:`unwrap_near`), so a line that crosses joint4 = pi
stays continuous and goes on beyond pi, within the URDF's real +-2 pi limits
(the collision check uses those limits along the line).  A wrap is not a jump.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from frida_bt.backends.motion.collision import CollisionChecker
from frida_bt.backends.motion.ik import IKOptions, IKSolver
from frida_bt.backends.motion.robot_model import unwrap_near

_STEP_IK = IKOptions(tolerance_position=2e-4, tolerance_orientation=2e-3, max_iterations=40, restarts=0)


@dataclass(frozen=True)
class CartesianPath:
    """The joint path of a straight TCP line, possibly partial.

    Attributes:
        path: (M, 6) joint waypoints from the start, rad (M >= 1).
        fraction: share of the line reached, 0..1.
        reason: why it stopped early ('' when complete).
    """

    path: np.ndarray
    fraction: float
    reason: str


def cartesian_path(ik: IKSolver, checker: CollisionChecker, q_start: np.ndarray, target: np.ndarray, *,
                   rng: np.random.Generator, target_link: str, step: float = 0.005,
                   rotation_step: float = 0.05, max_jump: float = 0.35, resolution: float = 0.02) -> CartesianPath:
    """Follow the straight line from the current TCP pose to ``target``.

    Args:
        ik: the IK solver.
        checker: configured collision checker (allowed contacts already set).
        q_start: current configuration, rad (within the real limits; may be beyond +-pi).
        target: 4x4 goal pose link_base <- target_link, metres.
        rng: for the IK call signature (no restarts are drawn).
        target_link: 'gripper_grasp_frame' or 'link_eef'.
        step: largest TCP translation between waypoints, metres.
        rotation_step: largest rotation between waypoints, rad.
        max_jump: largest joint change between waypoints, rad.
        resolution: collision-check resolution along each joint segment, rad.

    Returns:
        The path up to the first unreachable or colliding step.
    """
    start = ik.robot.fk(q_start, target_link)
    p0, p1 = start[:3, 3], np.asarray(target, dtype=float)[:3, 3]
    r0, r1 = start[:3, :3], np.asarray(target, dtype=float)[:3, :3]
    axis_angle = pin.log3(r0.T @ r1)
    n = max(1, int(np.ceil(max(np.linalg.norm(p1 - p0) / step, np.linalg.norm(axis_angle) / rotation_step))))
    path = [np.asarray(q_start, dtype=float)]
    with checker.within(ik.robot.real_limits):
        return _follow(ik, checker, path, (p0, p1, r0, axis_angle), n, rng=rng, target_link=target_link,
                       max_jump=max_jump, resolution=resolution)


def _follow(ik: IKSolver, checker: CollisionChecker, path: list[np.ndarray],
            line: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], n: int, *, rng: np.random.Generator,
            target_link: str, max_jump: float, resolution: float) -> CartesianPath:
    """Solve the ``n`` steps of ``line`` (p0, p1, r0, rotation vector) one by one from ``path[0]``."""
    p0, p1, r0, axis_angle = line
    real = ik.robot.real_limits
    for k in range(1, n + 1):
        s = k / n
        pose = np.eye(4)
        pose[:3, :3] = r0 @ pin.exp3(s * axis_angle)
        pose[:3, 3] = p0 + s * (p1 - p0)
        result = ik.solve(pose, path[-1], rng=rng, target_link=target_link, options=_STEP_IK)
        if not result.success:
            return CartesianPath(np.array(path), (k - 1) / n, f"no IK at {100 * s:.0f}% of the line")
        q = unwrap_near(result.q, path[-1])
        if not real.contains(q):
            return CartesianPath(np.array(path), (k - 1) / n, f"joint limit at {100 * s:.0f}% of the line")
        if float(np.abs(q - path[-1]).max()) > max_jump:
            return CartesianPath(np.array(path), (k - 1) / n, f"joint jump at {100 * s:.0f}% of the line")
        if not checker.motion_valid(path[-1], q, resolution):
            return CartesianPath(np.array(path), (k - 1) / n, f"collision at {100 * s:.0f}% of the line")
        path.append(q)
    return CartesianPath(np.array(path), 1.0, "")
