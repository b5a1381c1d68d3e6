"""The simulated parallel gripper: one driven joint, capped speed and force, contact state.

Only ``drive_joint`` has a motor; the five linkage joints follow it through
gear constraints (see :mod:`.robot`).  Closing uses a small torque and a
capped speed: an uncapped close at force >= 10 knocks a bottle off the table
(stack notes section 1).  A close or open Job finishes when the drive reaches
its end or stalls on an object.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from frida_bt.backends.jobs import StepJob
from frida_bt.types import GripperState

from .robot import RobotModel

DRIVE_OPEN = 0.0
DRIVE_CLOSED = 0.85
CLOSE_FORCE = 5.0
"""Drive torque while closing, N*m: about 19 N of pad force (stack notes)."""
OPEN_FORCE = 10.0
CLOSE_SPEED = 0.5
"""Drive speed cap, rad/s."""
OPEN_SPEED = 1.0
STALL_SPEED = 0.01
"""Drive speed under which the fingers count as stalled, rad/s."""
STALL_TIME = 0.1
"""Seconds the drive must stay stalled before a close or open finishes."""
MIN_MOVE_TIME = 0.15
"""Seconds before a stall may end a command (the drive needs time to start)."""
TIMEOUT = 4.0

# Pad-to-pad opening (m) against drive angle (rad), measured with
# getClosestPoints between the two finger links.
_DRIVE = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85)
_WIDTH = (0.0869, 0.0782, 0.0688, 0.0589, 0.0486, 0.0379, 0.0271, 0.0161, 0.0051, 0.0)


def drive_to_width(drive: float) -> float:
    """Return the pad-to-pad opening in metres for a drive angle in radians."""
    return float(np.interp(drive, _DRIVE, _WIDTH))


class SimGripper:
    """The Gripper backend of the sim (open, close, state) with contact readings.

    Args:
        p: the pybullet module.
        client: the physics client id.
        model: the loaded robot.
        clock: a callable returning sim seconds.
    """

    def __init__(self, p: Any, client: Any, model: RobotModel, clock: Any) -> None:
        self._p = p
        self._client = client
        self._model = model
        self._now = clock
        self._target = DRIVE_OPEN
        self._generation = 0
        self._command(DRIVE_OPEN, OPEN_FORCE, OPEN_SPEED)

    def drive(self) -> float:
        """Return the drive joint angle, rad (0 open, 0.85 closed)."""
        return float(self._p.getJointState(self._model.body, self._model.drive_joint, physicsClientId=self._client)[0])

    def open(self) -> StepJob[GripperState]:
        """Open fully; the job's value is the state once the fingers stop."""
        return self._start(DRIVE_OPEN, OPEN_FORCE, OPEN_SPEED)

    def close(self) -> StepJob[GripperState]:
        """Close until the fingers stall on an object or shut."""
        return self._start(DRIVE_CLOSED, CLOSE_FORCE, CLOSE_SPEED)

    def reset(self, drive: float = DRIVE_OPEN) -> None:
        """Teleport the fingers to ``drive`` and hold there (tests, scene setup)."""
        for j in (self._model.drive_joint, *self._model.mimic_joints):
            self._p.resetJointState(self._model.body, j, drive, 0.0, physicsClientId=self._client)
        self._command(drive, OPEN_FORCE if drive <= DRIVE_OPEN else CLOSE_FORCE, OPEN_SPEED)

    def state(self) -> GripperState:
        """Return the current opening, whether both pads touch something, and whether it is shut."""
        drive = self.drive()
        return GripperState(width=self.width(), contact=bool(self.touching()), closed=drive >= DRIVE_CLOSED - 0.02)

    def width(self) -> float:
        """Return the pad-to-pad distance in metres, measured between the finger links' shapes.

        Measured rather than read off the drive angle: under grip force the gear
        constraints give a little, and the drive-angle table then reads 2-3 mm narrow.
        """
        left, right = self._model.finger_links
        points = self._p.getClosestPoints(self._model.body, self._model.body, 0.2, left, right,
                                          physicsClientId=self._client)
        if not points:
            return drive_to_width(self.drive())
        return max(0.0, min(float(c[8]) for c in points))

    def touching(self) -> set[int]:
        """Return the bodies (other than the robot) that both finger pads touch."""
        per_finger = []
        for link in self._model.finger_links:
            contacts = self._p.getContactPoints(bodyA=self._model.body, linkIndexA=link, physicsClientId=self._client)
            per_finger.append({c[2] for c in contacts if c[2] != self._model.body})
        return per_finger[0] & per_finger[1]

    def pad_force(self) -> float:
        """Return the summed normal force of the finger pads on other bodies, N."""
        total = 0.0
        for link in self._model.finger_links:
            for c in self._p.getContactPoints(bodyA=self._model.body, linkIndexA=link, physicsClientId=self._client):
                if c[2] != self._model.body:
                    total += float(c[9])
        return total

    def _start(self, target: float, force: float, speed: float) -> StepJob[GripperState]:
        self._generation += 1
        generation = self._generation
        self._command(target, force, speed)
        started = self._now()
        still_since: list[float | None] = [None]

        def step() -> Any:
            if generation != self._generation:
                return self.state()  # superseded: report where the fingers are
            t = self._now()
            drive = self.drive()
            speed_now = abs(float(self._p.getJointState(self._model.body, self._model.drive_joint,
                                                        physicsClientId=self._client)[1]))
            if abs(drive - target) < 0.01:
                return self.state()
            if t - started > MIN_MOVE_TIME and speed_now < STALL_SPEED:
                still_since[0] = t if still_since[0] is None else still_since[0]
                if t - still_since[0] >= STALL_TIME:
                    return self.state()
            else:
                still_since[0] = None
            return self.state() if t - started > TIMEOUT else StepJob.PENDING

        return StepJob("gripper_close" if target > 0 else "gripper_open", step, on_cancel=self._hold_here)

    def _hold_here(self) -> None:
        self._generation += 1
        self._command(self.drive(), CLOSE_FORCE, CLOSE_SPEED)

    def _command(self, target: float, force: float, speed: float) -> None:
        self._target = target
        self._p.setJointMotorControl2(self._model.body, self._model.drive_joint, self._p.POSITION_CONTROL,
                                      targetPosition=target, force=force, maxVelocity=speed,
                                      physicsClientId=self._client)
