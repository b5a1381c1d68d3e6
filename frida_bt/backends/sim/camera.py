"""The eye-in-hand RGB-D camera: FRIDA's ZED 2 mount on the sim gripper, rendered by pybullet.

Mount: FRIDA's URDF puts its gripper on ``link_eef`` at z +0.046 with yaw
225 deg, and the ZED 2 on that gripper at xyz (0, -0.096, -0.005), rpy
(0, -45 deg, -90 deg).  The sim's ``link_eef`` (xarm_gripper_base_link) has
the orientation of FRIDA's, so the same chain applies; it puts the camera
0.096 m off the tool axis, looking 45 deg away from the approach direction,
which at ``table_stare`` (joint6 = 45 deg) is below the wrist looking forward
and 35 deg down at the table.  Mounting the ZED directly on link_eef (without
the gripper's yaw) would make it look at the ceiling.

Intrinsics are ZED-like: square pixels with fx = fy = 527 px at 1280 px
width (ZED 2 HD720), scaled with the width.  The principal point is where
TinyRenderer really puts it, measured against ray casts through each pixel:
cx = W/2, cy = H/2 - 1 in the convention that pixel (u, v) looks along
((u - cx)/fx, (v - cy)/fy, 1).  The textbook centre (W/2 - 0.5, H/2 - 0.5)
is half a pixel off in each axis, which costs 3 mm p95 on the table at 1 m.  Depth is linear along
the optical axis in metres, NaN where nothing was hit (the far plane, which
pybullet reports as d = 0.9999999 rather than 1: stack notes section 2) or
closer than ``min_depth``.  Optional noise grows with depth squared, as on a
stereo camera.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from frida_bt.types import CameraIntrinsics, Pose, RGBDFrame

from .geometry import rpy_matrix, transform
from .render_process import Image, render_image

ZED_FOCAL_PER_WIDTH = 527.0 / 1280.0
"""ZED 2 focal length in pixels per pixel of image width."""
NEAR = 0.02
FAR = 4.0
"""Render clipping planes, metres."""

_GRIPPER_ON_EEF = transform((0.0, 0.0, 0.046), rpy_matrix(0.0, 0.0, math.radians(225.0)))
_ZED_ON_GRIPPER = transform((0.0, -0.096, -0.005), rpy_matrix(0.0, math.radians(-45.0), math.radians(-90.0)))
_OPTICAL_IN_ZED = transform((0.0, 0.0, 0.0), np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]))
CAMERA_MOUNT = _GRIPPER_ON_EEF @ _ZED_ON_GRIPPER @ _OPTICAL_IN_ZED
"""link_eef <- camera_optical (x right, y down, z forward)."""


@dataclass(frozen=True)
class CameraNoise:
    """Optional depth corruption: ``depth_noise`` m of std at 1 m (grows with z^2), ``dropout`` pixel fraction."""

    depth_noise: float = 0.0
    dropout: float = 0.0
    min_depth: float = 0.1


def zed_intrinsics(width: int, height: int) -> CameraIntrinsics:
    """Return ZED-like pinhole intrinsics for a ``width`` x ``height`` image."""
    f = ZED_FOCAL_PER_WIDTH * width
    return CameraIntrinsics(width, height, f, f, width / 2.0, height / 2.0 - 1.0)


class SimCamera:
    """The FrameSource of the sim: renders on demand, deprojects to link_base, removes the robot.

    Args:
        p: the pybullet module.
        client: the physics client id.
        eef_matrix: a callable returning the 4x4 transform link_base <- link_eef.
        robot_body: the robot's body id (its pixels are removed from clouds).
        clock: a callable returning sim seconds (frame stamps).
        width: image width, pixels.
        height: image height, pixels.
        noise: optional depth noise and dropout.
        rng: the generator for noise (required when noise is on).
        renderer: renders ``(width, height, view, projection)`` into rgba, z buffer and segmentation
            (``render_process.Image``); default pybullet's TinyRenderer in this process.
    """

    def __init__(self, p: Any, client: int, eef_matrix: Any, robot_body: int, clock: Any, width: int, height: int,
                 noise: CameraNoise | None = None, rng: np.random.Generator | None = None,
                 renderer: Callable[[int, int, list[float], Any], Image] | None = None) -> None:
        self._p = p
        self._client = client
        self._eef_matrix = eef_matrix
        self._robot = robot_body
        self._now = clock
        self.intrinsics = zed_intrinsics(width, height)
        self.noise = noise or CameraNoise()
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._renderer = renderer if renderer is not None else partial(render_image, p, client)
        fovy = 2.0 * math.degrees(math.atan(height / (2.0 * self.intrinsics.fy)))
        self._projection = p.computeProjectionMatrixFOV(fovy, width / height, NEAR, FAR, physicsClientId=client)
        self.last_frame: RGBDFrame | None = None
        """The frame :meth:`capture` rendered last (what a recording shows of a perception call)."""

    def pose_matrix(self) -> np.ndarray:
        """Return link_base <- camera_optical now."""
        return np.asarray(self._eef_matrix()) @ CAMERA_MOUNT

    def capture(self) -> RGBDFrame:
        """Render one frame from the camera's current pose (segmentation filled with body ids)."""
        rgb, depth, seg, pose = self.render(self.pose_matrix())
        self.last_frame = RGBDFrame(rgb=rgb, depth=depth, intrinsics=self.intrinsics, camera_pose=pose,
                                    stamp=self._now(), segmentation=seg)
        return self.last_frame

    def render(self, camera: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, Pose]:
        """Render from a link_base <- camera_optical transform; return rgb (H,W,3), depth, seg, pose."""
        k = self.intrinsics
        gl_camera = camera @ np.diag([1.0, -1.0, -1.0, 1.0])  # OpenGL looks along -z with +y up
        view = np.linalg.inv(gl_camera)
        rgba, zbuf, seg = self._renderer(k.width, k.height, view.T.reshape(-1).tolist(), self._projection)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[:, :, :3].copy()
        zbuf = np.asarray(zbuf, dtype=np.float64).reshape(k.height, k.width)
        depth = FAR * NEAR / (FAR - (FAR - NEAR) * zbuf)
        seg = np.asarray(seg, dtype=np.int32).reshape(k.height, k.width)
        depth = self._corrupt(depth, seg)
        return rgb, depth, seg, Pose.from_matrix(camera)

    def _corrupt(self, depth: np.ndarray, seg: np.ndarray) -> np.ndarray:
        invalid = (depth >= 0.99 * FAR) | (seg < 0) | (depth < self.noise.min_depth)
        if self.noise.depth_noise > 0.0:
            depth = depth + self._rng.normal(0.0, 1.0, depth.shape) * self.noise.depth_noise * depth**2
        if self.noise.dropout > 0.0:
            invalid |= self._rng.random(depth.shape) < self.noise.dropout
        return np.where(invalid, np.nan, depth)

    def deproject(self, frame: RGBDFrame, mask: np.ndarray | None = None) -> np.ndarray:
        """Return the valid pixels (optionally only where ``mask``) as (N, 3) float64 points in link_base.

        Points come in row-major pixel order.
        """
        valid = np.isfinite(frame.depth)
        if mask is not None:
            valid &= mask
        k = frame.intrinsics
        index = np.flatnonzero(valid)
        # Pixel coordinates from the flat index: touching only the valid pixels keeps
        # this cache-friendly at 640x480 and up (a full per-pixel ray table is not).
        v, u = np.divmod(index, k.width)
        z = frame.depth.reshape(-1)[index]
        x = (u - k.cx) * (z / k.fx)
        y = (v - k.cy) * (z / k.fy)
        m = frame.camera_pose.matrix()
        # Elementwise rather than an (N, 3) @ (3, 3) matmul: that goes to a threaded
        # BLAS whose spinning threads cost 10x on a busy machine.
        points = np.empty((len(index), 3))
        for row in range(3):
            points[:, row] = m[row, 0] * x + m[row, 1] * y + m[row, 2] * z + m[row, 3]
        return points

    def point_cloud(self, frame: RGBDFrame) -> np.ndarray:
        """Return the frame's valid points in link_base as (N, 3) float64, the robot's own points removed."""
        mask = None if frame.segmentation is None else frame.segmentation != self._robot
        return self.deproject(frame, mask)
