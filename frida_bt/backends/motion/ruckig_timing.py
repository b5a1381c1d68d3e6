"""Time-parameterisation with ruckig: jerk-limited, within joint and TCP limits.

Two shapes of path, two ways, both without ruckig's intermediate waypoints
(in the community build those are computed by a remote cloud service; we never
set them):

* :func:`time_joint_path` -- a planned path of a few long straight segments:
  one rest-to-rest ruckig problem per segment with **Phase** synchronisation,
  which keeps the motion exactly on the straight (collision-checked) segment.
  The price is a stop at every waypoint, which smoothing keeps few.
* :func:`time_dense_path` -- a cartesian line turned into many close joint
  waypoints: a 1-DOF ruckig problem on the path parameter (TCP arc length),
  with its limits chosen so that no joint exceeds its own, then mapped back
  through the waypoints.  No stop at each 5 mm step.

TCP limits (FRIDA's PICK_VELOCITY, PICK_ACCELERATION) bound the speed of the
grasp frame: for a straight joint segment of direction ``d`` the TCP moves at
``|J_v(q) d| * s'``, so the segment's joint limits are scaled by the largest
``|J_v d|`` sampled along it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from ruckig import InputParameter, Result, Ruckig, Synchronization
from ruckig import Trajectory as RuckigTrajectory

from frida_bt.backends.motion.robot_model import GRASP_FRAME, RobotModel
from frida_bt.constants import PICK_ACCELERATION, PICK_VELOCITY
from frida_bt.errors import BackendError
from frida_bt.types import Code, FailureKind, Trajectory

JOINT_ACCELERATION_LIMIT = 10.0
"""rad/s^2: the xArm6's joint acceleration limit (FRIDA's joint_limits.yaml); the URDF has none."""
JERK_PER_ACCELERATION = 10.0
"""max jerk = this x max acceleration, 1/s."""


@dataclass(frozen=True)
class TimingLimits:
    """Limits a timed trajectory must respect.

    Attributes:
        velocity: (6,) joint velocity limits, rad/s.
        acceleration: (6,) joint acceleration limits, rad/s^2.
        jerk: (6,) joint jerk limits, rad/s^3.
        tcp_velocity: grasp-frame speed limit, m/s (0 = none).
        tcp_acceleration: grasp-frame acceleration limit, m/s^2 (0 = none).
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    tcp_velocity: float = PICK_VELOCITY
    tcp_acceleration: float = PICK_ACCELERATION

    @staticmethod
    def scaled(robot: RobotModel, velocity_scale: float, acceleration_scale: float,
               tcp_velocity: float = PICK_VELOCITY, tcp_acceleration: float = PICK_ACCELERATION) -> TimingLimits:
        """Return the robot's limits scaled by MoveIt-style factors in (0, 1]."""
        v = robot.limits.velocity * float(np.clip(velocity_scale, 1e-3, 1.0))
        a = np.full(6, JOINT_ACCELERATION_LIMIT) * float(np.clip(acceleration_scale, 1e-3, 1.0))
        return TimingLimits(v, a, a * JERK_PER_ACCELERATION, tcp_velocity, tcp_acceleration)


def time_joint_path(robot: RobotModel, path: np.ndarray, limits: TimingLimits, dt: float = 0.01) -> Trajectory:
    """Time a joint path segment by segment, rest to rest, Phase-synchronised.

    Args:
        robot: the arm (for the TCP speed bound).
        path: (M, 6) waypoints, rad.
        limits: joint and TCP limits.
        dt: sample period of the output, seconds.

    Returns:
        The sampled trajectory; its positions stay on the straight segments.
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    times, pos, vel = [np.zeros(1)], [path[:1]], [np.zeros((1, 6))]
    t0 = 0.0
    for qa, qb in zip(path[:-1], path[1:]):
        if np.allclose(qa, qb, atol=1e-12):
            continue
        gain = _tcp_gain(robot, qa, qb)
        vmax, amax = _segment_limits(qb - qa, gain, limits)
        traj = _solve(qa, qb, vmax, amax, amax * JERK_PER_ACCELERATION)
        ts = _sample_times(traj.duration, dt)
        samples = [traj.at_time(float(t)) for t in ts]
        times.append(t0 + ts)
        pos.append(np.array([s[0] for s in samples]))
        vel.append(np.array([s[1] for s in samples]))
        t0 += traj.duration
    return Trajectory(np.concatenate(times), np.concatenate(pos), np.concatenate(vel))


def time_dense_path(robot: RobotModel, path: np.ndarray, limits: TimingLimits, dt: float = 0.01) -> Trajectory:
    """Time a densely sampled path as one 1-DOF ruckig motion along its TCP arc length.

    Args:
        robot: the arm.
        path: (M, 6) close waypoints (e.g. IK along a line), rad.
        limits: joint and TCP limits.
        dt: sample period, seconds.

    Returns:
        The sampled trajectory, rest to rest.
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    tcp = np.array([robot.fk(q, GRASP_FRAME)[:3, 3] for q in path])
    step = np.maximum(np.linalg.norm(np.diff(tcp, axis=0), axis=1), 1e-9)
    s = np.concatenate([[0.0], np.cumsum(step)])
    if len(path) < 2 or s[-1] < 1e-6:
        return Trajectory(np.zeros(1), path[:1].copy(), np.zeros((1, 6)))
    dq_ds = np.abs(np.diff(path, axis=0)) / step[:, None]  # rad per metre, per segment
    worst = np.maximum(dq_ds.max(axis=0), 1e-9)
    v = float(np.min(limits.velocity / worst))
    a = float(np.min(limits.acceleration / worst))
    if limits.tcp_velocity > 0:
        v = min(v, limits.tcp_velocity)
    if limits.tcp_acceleration > 0:
        a = min(a, limits.tcp_acceleration)
    traj = _solve(np.zeros(1), np.array([s[-1]]), np.array([v]), np.array([a]), np.array([a * JERK_PER_ACCELERATION]))
    ts = _sample_times(traj.duration, dt)
    samples = [traj.at_time(float(t)) for t in ts]
    sv = np.array([x[0][0] for x in samples])
    sd = np.array([x[1][0] for x in samples])
    pos = np.stack([np.interp(sv, s, path[:, j]) for j in range(6)], axis=1)
    seg = np.clip(np.searchsorted(s, sv, side="right") - 1, 0, len(step) - 1)
    slope = np.diff(path, axis=0) / step[:, None]
    vel = slope[seg] * sd[:, None]
    times = np.concatenate([[0.0], ts])
    return Trajectory(times, np.vstack([path[:1], pos]), np.vstack([np.zeros((1, 6)), vel]))


def _tcp_gain(robot: RobotModel, qa: np.ndarray, qb: np.ndarray, samples: int = 5) -> float:
    """Largest TCP speed per unit joint-space speed along qa -> qb, m/rad."""
    d = (qb - qa) / np.linalg.norm(qb - qa)
    fid = robot.frame_id(GRASP_FRAME)
    gain = 0.0
    for t in np.linspace(0.0, 1.0, samples):
        q = qa + t * (qb - qa)
        pin.forwardKinematics(robot.model, robot.data, q)
        jac = pin.computeFrameJacobian(robot.model, robot.data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        gain = max(gain, float(np.linalg.norm(jac[:3] @ d)))
    return gain * 1.1  # margin for the speed between samples


def _segment_limits(delta: np.ndarray, gain: float, limits: TimingLimits) -> tuple[np.ndarray, np.ndarray]:
    """Joint limits for one straight segment that also keep the TCP within its limits."""
    vmax, amax = limits.velocity.copy(), limits.acceleration.copy()
    direction = np.abs(delta) / np.linalg.norm(delta)
    if gain > 1e-9:
        # Along the segment every joint moves at direction_i * s'; cap s' by the TCP limit.
        if limits.tcp_velocity > 0:
            vmax = np.minimum(vmax, np.maximum(direction * limits.tcp_velocity / gain, 1e-6))
        if limits.tcp_acceleration > 0:
            amax = np.minimum(amax, np.maximum(direction * limits.tcp_acceleration / gain, 1e-6))
    return vmax, amax


def _solve(qa: np.ndarray, qb: np.ndarray, vmax: np.ndarray, amax: np.ndarray, jmax: np.ndarray) -> RuckigTrajectory:
    """One rest-to-rest ruckig problem (no intermediate waypoints, ever)."""
    dofs = len(qa)
    otg, inp, out = Ruckig(dofs), InputParameter(dofs), RuckigTrajectory(dofs)
    inp.current_position, inp.target_position = list(qa), list(qb)
    inp.current_velocity = inp.current_acceleration = [0.0] * dofs
    inp.target_velocity = inp.target_acceleration = [0.0] * dofs
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(vmax), list(amax), list(jmax)
    inp.synchronization = Synchronization.Phase
    result = otg.calculate(inp, out)
    if result not in (Result.Working, Result.Finished):
        raise BackendError(FailureKind.PLANNING, Code.PLAN_FAILED, f"ruckig could not time a segment: {result}")
    return out


def _sample_times(duration: float, dt: float) -> np.ndarray:
    """Sample instants in (0, duration], the end included exactly."""
    n = max(1, int(np.ceil(duration / dt)))
    return np.linspace(duration / n, duration, n)
