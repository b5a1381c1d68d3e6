"""Hand geometry of the simulated xArm gripper, in ``gripper_grasp_frame``.

The grasp generator models the hand as a few axis-aligned boxes in the grasp
frame (+z approach, +y closing axis, origin at the pad centre, which sits
``GRASP_FRAME_OFFSET`` = 0.15 m along the flange's +z).  Every figure below was
measured on pybullet_data's ``xarm/xarm6_with_gripper.urdf`` with pybullet
3.2.7, arm at q = 0 (gripper pointing down), by casting rays against the
links' collision shapes -- which for moving links are the convex hulls of the
finger meshes, i.e. exactly what physics collides with -- and cross-checked
with ``getAABB`` per link:

* rays from the closing axis outward along +-y at z steps of 2.5 mm, at
  drive 0 (open) to 0.85 (closed): first hit = the pad's inner face (link 9 /
  12) or, above the pads, the inner knuckle (link 10 / 13);
* rays inward from y = 0.12 m: the finger's outer face;
* rays along x across the finger: its extent along x;
* rays up the approach axis: the gripper base's front face (link 7).

Measured, in the flange frame (z along the approach):

======  ===========  ==================  ============================
drive   opening (m)  pad z range (m)     inner knuckle |y| at z=0.12
======  ===========  ==================  ============================
0.00    0.087        0.1175 - 0.1625     0.046 (beside the pads)
0.20    0.069        0.1225 - 0.1700     0.037
0.40    0.049        0.1250 - 0.1725     0.027
0.60    0.027        0.1275 - 0.1750     0.018
0.85    0.000        0.1275 - 0.1750     0.006
======  ===========  ==================  ============================

So the pads are 45 mm long and slide ~12 mm forward as they close; the
inner knuckles close with the pads and block the gap from z = 0.120-0.125 m
back (the "object enters only ~2.5 cm above the pad centre" of the stack
notes).  Finger: |x| <= 0.017 m; 19 mm thick at the pads, up to 33 mm near
the knuckles; outer knuckles reach |y| = 0.0905 m at z 0.03-0.13 m; gripper
base: |x| <= 0.0405, |y| <= 0.0541, z from -0.012 to its front face at 0.104 m.
``tests/grasping/test_hand.py`` re-measures the key figures with pybullet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frida_bt.constants import GRASP_FRAME_OFFSET


@dataclass(frozen=True)
class HandGeometry:
    """The gripper as boxes in ``gripper_grasp_frame`` (metres; z = 0 at the pad centre)."""

    opening: float = 0.087
    """Pad-to-pad distance when fully open (the pre-grasp opening)."""
    finger_half_x: float = 0.017
    """Half the finger's extent along x (GPD's hand_height / 2)."""
    finger_thickness: float = 0.020
    """Finger thickness along the closing axis at the pads."""
    tip_open: float = 0.0125
    """Pad tip z when open; the tips slide forward while closing (see ``tip_z``)."""
    tip_closed: float = 0.025
    """Pad tip z at widths <= ``tip_closed_width``."""
    tip_closed_width: float = 0.038
    palm_z: float = -0.027
    """The inner knuckles stop an object entering the gap beyond this z."""
    knuckle_half_y: float = 0.0905
    knuckle_half_x: float = 0.017
    knuckle_front_z: float = -0.035
    """Front of the outer knuckles (link 8 / 11), which reach out to ``knuckle_half_y``."""
    base_front_z: float = -0.046
    """The gripper base's front face (0.104 m from the flange)."""
    base_back_z: float = -0.162
    base_half_x: float = 0.0405
    base_half_y: float = 0.0541
    wrist_back_z: float = -0.30
    """The wrist and forearm behind the gripper, as a column (conservative)."""
    wrist_half: float = 0.05
    flange_offset: float = GRASP_FRAME_OFFSET
    """Distance from the flange (link_eef) to the pad centre along +z."""

    def tip_z(self, width: np.ndarray | float) -> np.ndarray:
        """Return the pad tips' z when closed on an object ``width`` wide (metres).

        The measured tip moves linearly from ``tip_open`` at the full opening to
        ``tip_closed`` at ``tip_closed_width``; interpolation keeps it conservative.
        """
        w = np.asarray(width, dtype=np.float64)
        t = np.clip((self.opening - w) / (self.opening - self.tip_closed_width), 0.0, 1.0)
        return self.tip_open + t * (self.tip_closed - self.tip_open)

    def profiles(self) -> np.ndarray:
        """Return the hand's front faces as rows (half_x, y_lo, y_hi, front_z).

        Seen along the approach, the hand is a set of bands: a point with
        |x| < half_x and y_lo <= |y - c| < y_hi (c: the hand centre on the closing
        axis) collides unless its z in the grasp frame exceeds front_z.  Rows:
        the fingers (open; their tips), the gap between them (the knuckle stop),
        the outer knuckles, and the gripper base.
        """
        half_open = self.opening / 2.0
        outer = half_open + self.finger_thickness
        return np.array(
            [
                [self.finger_half_x, half_open, outer, self.tip_open],
                [self.knuckle_half_x, 0.0, half_open, self.palm_z],
                [self.knuckle_half_x, outer, self.knuckle_half_y, self.knuckle_front_z],
                [self.base_half_x, 0.0, self.base_half_y, self.base_front_z],
            ]
        )

    def body_boxes(self, tip: float | None = None) -> np.ndarray:
        """Return the hand as (B, 2, 3) [min, max] box corners, fingers at full opening.

        Args:
            tip: pad-tip z to use for the fingers (default: the fully closed tip,
                the farthest the tips reach), metres.
        """
        half_open = self.opening / 2.0
        outer = half_open + self.finger_thickness
        fx, kx = self.finger_half_x, self.knuckle_half_x
        tip = self.tip_closed if tip is None else tip
        boxes = [
            [[-fx, half_open, self.knuckle_front_z], [fx, outer, tip]],
            [[-fx, -outer, self.knuckle_front_z], [fx, -half_open, tip]],
            [[-kx, -self.knuckle_half_y, self.base_front_z - 0.06], [kx, self.knuckle_half_y, self.knuckle_front_z]],
            [[-self.base_half_x, -self.base_half_y, self.base_back_z],
             [self.base_half_x, self.base_half_y, self.base_front_z]],
            [[-self.wrist_half, -self.wrist_half, self.wrist_back_z],
             [self.wrist_half, self.wrist_half, self.base_back_z]],
        ]
        return np.asarray(boxes, dtype=np.float64)

    def box_corners(self, tip: float | None = None) -> np.ndarray:
        """Return the (B*8, 3) corners of :meth:`body_boxes`."""
        boxes = self.body_boxes(tip)
        sel = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        return np.stack([boxes[:, sel[:, a], a] for a in range(3)], axis=-1).reshape(-1, 3)


SIM_HAND = HandGeometry()
"""The simulated xArm gripper, as measured (see the module docstring)."""
