"""Small rigid-transform helpers shared by the sim modules (numpy only).

Quaternions are xyzw like pybullet and :class:`~frida_bt.types.Pose`; 4x4
matrices are homogeneous transforms ``parent <- child``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from frida_bt.types import Pose


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Return the 3x3 rotation of URDF/ROS fixed-axis roll-pitch-yaw, ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def quat_matrix(q: Sequence[float]) -> np.ndarray:
    """Return the 3x3 rotation of an xyzw quaternion."""
    x, y, z, w = (float(c) for c in q)
    return Pose((0.0, 0.0, 0.0), (x, y, z, w)).matrix()[:3, :3]


def matrix_quat(r: np.ndarray) -> tuple[float, float, float, float]:
    """Return the xyzw quaternion of a 3x3 rotation."""
    m = np.eye(4)
    m[:3, :3] = r
    return Pose.from_matrix(m).orientation


def transform(position: Sequence[float], rotation: np.ndarray | None = None) -> np.ndarray:
    """Return the 4x4 transform of a position (metres) and a 3x3 rotation (identity if None)."""
    out = np.eye(4)
    out[:3, 3] = position
    if rotation is not None:
        out[:3, :3] = rotation
    return out


def pose_transform(position: Sequence[float], orientation: Sequence[float]) -> np.ndarray:
    """Return the 4x4 transform of a pybullet (position, xyzw orientation) pair."""
    return transform(position, quat_matrix(orientation))


def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """Return the xyzw quaternion of a rotation by ``yaw`` radians about +z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def tilt_angle(orientation: Sequence[float]) -> float:
    """Return the angle in radians between a body's +z axis and the world's +z axis."""
    z_axis = quat_matrix(orientation)[:, 2]
    return math.acos(max(-1.0, min(1.0, float(z_axis[2]))))
