"""A path constraint for carrying a held object: the object's up direction keeps its tilt.

A planned joint path between two poses of the same orientation may still swing the
hand through any orientation midway; with a can held 4 cm above its centre of mass
that swing pivots it in the fingers (17 deg measured in a place run).  The limit is
on the world vertical as the hand holds it, not on the approach axis: a can held
from the side has its axis across the approach, and a roll about the approach axis,
which leaves that axis where it was, laid such cans on their side (93 deg in place
seed 1160).  The constraint is a state-validity term, so OMPL, the straight-segment
check, the shortcutting and IK all honour it through the one checker.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from frida_bt.backends.motion.robot_model import RobotModel


@dataclass(frozen=True)
class TiltLimit:
    """States that keep the start's world-up direction, fixed in the hand, within ``max_angle`` of up.

    Attributes:
        up: the start's world z expressed in the joint6 (wrist) frame: the held object's up.
        max_angle: allowed tilt of that direction from world z, rad.
        robot: the arm model (batched forward kinematics).
    """

    up: tuple[float, float, float]
    max_angle: float
    robot: RobotModel = field(repr=False, compare=False)

    @staticmethod
    def from_start(robot: RobotModel, q: np.ndarray, max_angle: float) -> TiltLimit:
        """Return the limit that keeps what is up in the hand at ``q`` within ``max_angle`` rad of up."""
        wrist = robot.fk_batch(np.atleast_2d(np.asarray(q, dtype=float)))[0, 5, :3, :3]
        return TiltLimit(tuple(float(v) for v in wrist.T[:, 2]), float(max_angle), robot)

    def ok_batch(self, qs: np.ndarray) -> np.ndarray:
        """Return a (N,) boolean array: True where the held up direction is within the limit."""
        wrist = self.robot.fk_batch(np.atleast_2d(qs))[:, 5, :3, :3]
        return (wrist @ np.asarray(self.up))[:, 2] >= math.cos(self.max_angle) - 1e-9

    def key(self) -> tuple[float, ...]:
        """Return a hashable identity (remembered free edges are valid only under the same limit)."""
        return (*self.up, self.max_angle)
