"""Force-guarded descent: move the TCP straight down slowly and stop on contact.

FRIDA's force_guarded_descent (xArm mode 5, -12 mm/s) judged contact from
joint efforts: a jump of > 2.5 N on any joint but J1/J6 against the value
0.3 s earlier for 3 consecutive samples, or > 15 N from a baseline.  Its known
faults: the absolute threshold false-tripped on gravity drift as the arm
changed posture (the gripper closed in the air), J1/J6 drifted, and the depth
was open loop (elapsed x speed).  This controller keeps the jump detector and
fixes the rest:

* efforts are compared **after removing the gravity torque** of the current
  posture (pinocchio's ``computeGeneralizedGravity``), so the absolute test
  measures contact, not posture; the baseline is the residual's median over
  0.2 s once the start-up transient (0.3 s) is over, and the residual at rest
  (the first sample, before any command) is a second one: a held object that
  touches within the first 0.5 s would otherwise load the baseline itself, and
  the fingers then slid 2.6 cm down a can until the palm hit it (place seed 1075);
* only J2, J3, J5 are watched (the joints a vertical push loads);
* a stall (the TCP moving at < 30 % of the commanded speed) counts as contact
  too: a blocked arm is a contact whatever the efforts say;
* depth and contact height come from forward kinematics of the measured joints.

The TCP is driven by joint velocities from a damped pseudo-inverse of the
Jacobian, with small corrections that hold its x, y and orientation.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from frida_bt.backends.base import ArmDriver
from frida_bt.backends.jobs import StepJob
from frida_bt.backends.motion.robot_model import GRASP_FRAME, RobotModel
from frida_bt.types import DescentResult


@dataclass(frozen=True)
class DescentConfig:
    """Contact detection and control gains of the guarded descent.

    Attributes:
        watched: joint indices (0-based) whose efforts are judged: J2, J3, J5.
        settle_time: seconds after the start that are ignored (acceleration transients).
        baseline_time: seconds after ``settle_time`` whose median residual is the baseline.
        window: the jump test compares with the residual this many seconds earlier.
        jump: residual change that counts as a jump, N*m.
        consecutive: samples in a row a jump must last.
        absolute: residual change from the baseline that trips at once, N*m.
        stall_ratio: measured/commanded speed below which the TCP counts as stalled.
        stall_time: seconds a stall must last.
        gain: position/orientation hold gain, 1/s.
        damping: pseudo-inverse damping.
        timeout_margin: seconds allowed beyond max_distance / speed.
    """

    watched: tuple[int, ...] = (1, 2, 4)
    settle_time: float = 0.3
    baseline_time: float = 0.2
    window: float = 0.3
    jump: float = 1.5
    consecutive: int = 3
    absolute: float = 4.0
    stall_ratio: float = 0.3
    stall_time: float = 0.25
    gain: float = 2.0
    damping: float = 1e-4
    timeout_margin: float = 2.0


class ContactDetector:
    """Judges contact from gravity-compensated effort residuals and TCP progress."""

    def __init__(self, config: DescentConfig) -> None:
        self.config = config
        self._history: deque[tuple[float, np.ndarray]] = deque()
        self._early: list[np.ndarray] = []
        self._baseline: np.ndarray | None = None
        self._rest: np.ndarray | None = None
        self._run = 0
        self._stall_since: float | None = None
        self.reason = ""

    def update(self, t: float, residual: np.ndarray, speed_ratio: float) -> bool:
        """Feed one sample (t seconds since start; the first one at rest); return True on contact
        (reason in ``reason``)."""
        cfg = self.config
        r = residual[list(cfg.watched)]
        if self._rest is None:
            self._rest = r
        if t < cfg.settle_time:
            return False
        self._history.append((t, r))
        if np.any(np.abs(r - self._rest) > cfg.absolute):
            self.reason = "effort above rest"
            return True
        if t < cfg.settle_time + cfg.baseline_time:
            self._early.append(r)
            return False
        if self._baseline is None:
            self._baseline = np.median(np.array(self._early or [r]), axis=0)
        while len(self._history) > 1 and self._history[1][0] <= t - cfg.window:
            self._history.popleft()
        old_t, old = self._history[0]
        jumped = old_t <= t - cfg.window and bool(np.any(np.abs(r - old) > cfg.jump))
        self._run = self._run + 1 if jumped else 0
        if self._run >= cfg.consecutive:
            self.reason = "effort jump"
            return True
        if np.any(np.abs(r - self._baseline) > cfg.absolute):
            self.reason = "effort above baseline"
            return True
        if speed_ratio < cfg.stall_ratio:
            self._stall_since = t if self._stall_since is None else self._stall_since
            if t - self._stall_since >= cfg.stall_time:
                self.reason = "stalled"
                return True
        else:
            self._stall_since = None
        return False


class GuardedDescent:
    """A descent in progress: :meth:`step` once per tick, until it returns a DescentResult."""

    def __init__(self, robot: RobotModel, driver: ArmDriver, now: Callable[[], float], speed: float,
                 max_distance: float, config: DescentConfig | None = None) -> None:
        self.robot, self.driver, self._now = robot, driver, now
        self.speed, self.max_distance = abs(float(speed)), float(max_distance)
        self.config = config or DescentConfig()
        self.detector = ContactDetector(self.config)
        self._fid = robot.frame_id(GRASP_FRAME)
        self._start_pose = robot.fk(np.asarray(driver.joints()), GRASP_FRAME)
        self._t0 = now()
        self._last: tuple[float, float] | None = None

    def job(self) -> StepJob[DescentResult]:
        """Return the StepJob that runs this descent; cancel stops the arm."""
        return StepJob("guarded_descent", self.step, on_cancel=self.driver.stop)

    def step(self) -> object:
        """Judge the last sample, then command the next velocity; return PENDING or the result."""
        q = np.asarray(self.driver.joints(), dtype=float)
        t = self._now() - self._t0
        pose = self.robot.fk(q, GRASP_FRAME)
        descended = float(self._start_pose[2, 3] - pose[2, 3])
        ratio = self._speed_ratio(t, descended)
        gravity = pin.computeGeneralizedGravity(self.robot.model, self.robot.data, q)
        residual = np.asarray(self.driver.efforts(), dtype=float) - gravity
        if self.detector.update(t, residual, ratio):
            self.driver.stop()
            return DescentResult(max(descended, 0.0), True, float(pose[2, 3]))
        if descended >= self.max_distance or t > self.max_distance / max(self.speed, 1e-6) + self.config.timeout_margin:
            self.driver.stop()
            return DescentResult(max(descended, 0.0), False, float(pose[2, 3]))
        self.driver.set_joint_velocities(self._velocity(q, pose))
        return StepJob.PENDING

    def _speed_ratio(self, t: float, descended: float) -> float:
        """Measured / commanded downward speed since the previous sample (1.0 before there is one)."""
        last, self._last = self._last, (t, descended)
        if last is None or t - last[0] <= 1e-9:
            return 1.0
        return (descended - last[1]) / (t - last[0]) / max(self.speed, 1e-9)

    def _velocity(self, q: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """Joint velocities for a downward TCP twist that holds x, y and orientation."""
        cfg = self.config
        twist = np.zeros(6)
        twist[:2] = cfg.gain * (self._start_pose[:2, 3] - pose[:2, 3])
        twist[2] = -self.speed
        twist[3:] = cfg.gain * (pose[:3, :3] @ pin.log3(pose[:3, :3].T @ self._start_pose[:3, :3]))
        pin.forwardKinematics(self.robot.model, self.robot.data, q)
        jac = pin.computeFrameJacobian(self.robot.model, self.robot.data, q, self._fid, pin.LOCAL_WORLD_ALIGNED)
        return jac.T @ np.linalg.solve(jac @ jac.T + cfg.damping * np.eye(6), twist)
