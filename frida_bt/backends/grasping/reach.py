"""Grasp ranking by the arm's own IK: the reach check and the wrist turn, over any motion backend.

Both need only a little of a motion backend, the :class:`ArmReach` Protocol
(``PlannedMotion`` implements it; a ROS 2 backend can, over its IK service),
so any bundle that has a GPD-style grasp generator and an arm can rank with
them:

    grasping = WristGrasping(motion, wrist_rng, reach=ik_reach(motion, reach_rng), rng=..., time_budget_s=...)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any, Protocol

import numpy as np

from frida_bt.backends.grasping.gpd import GpdGrasping
from frida_bt.constants import APPROACH_DISTANCE
from frida_bt.types import Cluster, Grasp, Pose

WRIST_MARGIN = 0.5 * np.pi
"""A grasp whose IK has |joint6| above this, rad, is turned by pi about its approach if that helps."""
_TURN_Z = np.diag([-1.0, -1.0, 1.0, 1.0])
"""A turn by pi about z (the approach axis of gripper_grasp_frame)."""
REACH_RESTARTS = 3
"""IK restarts per pose in the grasp reach check."""
REACH_MAX_JUMP = 1.0
"""Largest joint change from pre-grasp to grasp, rad: more means the straight descent flips
the wrist on the way (the cartesian move then stops at a 'joint jump')."""


class IKAnswer(Protocol):
    """What :meth:`ArmReach.quick_ik` answers."""

    success: bool
    q: np.ndarray


class ArmReach(Protocol):
    """What the reach check and the wrist turn need of a motion backend."""

    def planning_joints(self) -> np.ndarray:
        """The arm's measured joints, rad, within the planning limits."""
        ...

    def scene_ids(self) -> tuple[str, ...]:
        """The ids of the objects in the planning scene."""
        ...

    def quick_ik(self, pose: np.ndarray, seed: np.ndarray, *, rng: np.random.Generator, restarts: int,
                 allowed: Sequence[str] | None) -> IKAnswer:
        """IK of gripper_grasp_frame at ``pose`` (4x4, link_base) from ``seed`` with few ``restarts``;
        collision-free in the planning scene with contacts of ``allowed`` ignored, or unchecked when None."""
        ...


def ik_reach(arm: ArmReach, rng: np.random.Generator) -> Callable[[np.ndarray], np.ndarray]:
    """Return a reach function for ``GpdGrasping(reach=...)``: 1 where the pre-grasp and the grasp
    both have a collision-free IK solution, in the motion backend's planning scene, else 0.

    GPD's own reach term is a proxy (approach from the arm's side); ranking with
    real IK means the candidates the tree tries in order are ones the arm can reach,
    instead of spending the budget on poses that fold link5 onto the base, or
    whose straight descent flips the wrist (pre-grasp and grasp IK far apart).  The
    objects on the table may touch (the one grasped is among them: the fingers close
    on it; which one it is the scene does not say); a few restarts only, so that the
    check costs milliseconds per candidate.  Each call passes its allowed set with
    its queries, so it changes nothing a plan sees.
    """
    def reach(poses: np.ndarray) -> np.ndarray:
        allowed = tuple(i for i in arm.scene_ids() if i != "table" and not i.startswith("other_"))
        q_now = arm.planning_joints()
        out = np.zeros(len(poses))
        for i, pose in enumerate(poses):  # one seeded descent per pose: IK is sequential
            pre = pose.copy()
            pre[:3, 3] -= APPROACH_DISTANCE * pose[:3, 2]
            first = arm.quick_ik(pre, q_now, rng=rng, restarts=REACH_RESTARTS, allowed=allowed)
            if not first.success:
                continue
            second = arm.quick_ik(pose, first.q, rng=rng, restarts=REACH_RESTARTS, allowed=allowed)
            jump = np.abs(np.angle(np.exp(1j * (second.q - first.q)))).max()
            out[i] = float(second.success and jump <= REACH_MAX_JUMP)
        return out

    return reach


class WristGrasping(GpdGrasping):
    """GpdGrasping whose grasps are turned by pi about their approach when that keeps joint6 off +-pi.

    A parallel gripper is symmetric about its approach axis, so a grasp and the
    same grasp turned by pi are one grasp to the object but not to the arm: the
    planning model limits joint6 to +-pi, and a grasp whose IK lands near the
    limit makes every straight line past it (descent, lift) wrap joint6 by 2 pi,
    which the cartesian mover rejects as a joint jump (measured: 4 of 5 frontal
    descents of one bottle scene).  The turn with joint6 nearer 0 is kept.
    """

    def __init__(self, arm: ArmReach, ik_rng: np.random.Generator, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._arm, self._ik_rng = arm, ik_rng

    def compute(self, cluster: Cluster, config: str, max_candidates: int) -> tuple[Grasp, ...]:
        """Search and rank as GpdGrasping, then pick each grasp's wrist-friendly turn."""
        return tuple(self._turned(g) for g in super().compute(cluster, config, max_candidates))

    def _turned(self, grasp: Grasp) -> Grasp:
        q_now = self._arm.planning_joints()
        pose = grasp.pose.matrix()
        turned = pose @ _TURN_Z
        a = self._arm.quick_ik(pose, q_now, rng=self._ik_rng, restarts=REACH_RESTARTS, allowed=None)
        if a.success and abs(a.q[5]) <= WRIST_MARGIN:
            return grasp
        b = self._arm.quick_ik(turned, q_now, rng=self._ik_rng, restarts=REACH_RESTARTS, allowed=None)
        if b.success and (not a.success or abs(b.q[5]) < abs(a.q[5])):
            return replace(grasp, pose=Pose.from_matrix(turned, grasp.pose.frame))
        return grasp


__all__ = ["ArmReach", "REACH_MAX_JUMP", "REACH_RESTARTS", "WRIST_MARGIN", "WristGrasping", "ik_reach"]
