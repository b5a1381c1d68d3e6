"""The xArm6 + gripper as pinocchio and coal models: kinematics, limits, TCP frames.

This is the bottom of the motion backend: IK, collision checking, planning and
guarded descent all read the arm from one :class:`RobotModel`.  It is built from
the sim's URDF (pybullet_data's ``xarm/xarm6_with_gripper.urdf``) so that what
we plan with is what pybullet simulates.

Choices and why:

* The gripper's six joints (one drive, five mimics) are **locked** at a chosen
  opening with ``buildReducedModel``, leaving the 6 arm joints (nq = 6).  The
  planner never moves the fingers; the gripper backend does.  The default
  opening is fully open, the widest finger envelope, so planning is
  conservative.
* Every collision mesh is replaced by its coal convex hull
  (``buildConvexHull``; never ``buildConvexRepresentation``, which misses
  contacts -- see the project's stack notes).
* Two OP frames are added: ``link_eef`` (FRIDA's flange name, on the sim's
  ``xarm_gripper_base_link``) and ``gripper_grasp_frame``, ``GRASP_FRAME_OFFSET``
  along its +z, same orientation (+z approach, +y closing axis).
* Joints 1, 4 and 6 are limited to +-pi for planning and IK: the URDF's +-2 pi
  makes two copies of every pose and invites base wraps.  Joint 3's lower limit
  (-3.93 rad) is kept as is: it is never wrapped.  The URDF's limits are kept
  as ``real_limits``: the arm may be beyond +-pi (a straight line that crosses
  joint4 = pi keeps going), and a plan from there is made within
  :func:`limits_around` the start, so nothing is ever wrapped mid-motion.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from frida_bt.constants import GRASP_FRAME_OFFSET, JOINT_NAMES, LINK_EEF

GRASP_FRAME = "gripper_grasp_frame"
EEF_FRAME = "link_eef"
TARGET_LINKS = (GRASP_FRAME, EEF_FRAME)
GRIPPER_DRIVE = "drive_joint"
GRIPPER_JOINTS = (
    "drive_joint",
    "left_finger_joint",
    "left_inner_knuckle_joint",
    "right_outer_knuckle_joint",
    "right_finger_joint",
    "right_inner_knuckle_joint",
)
"""The gripper joints: all five others mimic ``drive_joint`` with multiplier 1."""

_WRAPPED_JOINTS = (0, 3, 5)
"""joint1, joint4, joint6 (0-based): limited to +-pi for planning."""
PERIODIC = np.isin(np.arange(6), _WRAPPED_JOINTS)
"""(6,) mask of the joints whose positions repeat every 2 pi (joint1, joint4, joint6)."""


def default_urdf() -> tuple[str, list[str]]:
    """Return the sim's URDF path and the package dirs its meshes need.

    Returns:
        ``(urdf_path, package_dirs)`` inside pybullet_data.
    """
    import pybullet_data

    root = os.path.join(pybullet_data.getDataPath(), "xarm")
    return os.path.join(root, "xarm6_with_gripper.urdf"), [root]


@dataclass(frozen=True)
class JointLimits:
    """Arm joint limits used for planning, joint1..joint6.

    Attributes:
        lower: lower position limits, rad.
        upper: upper position limits, rad.
        velocity: velocity limits, rad/s.
        effort: effort limits, N*m.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray

    def contains(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        """Return True when ``q`` is within the limits (``tol`` rad slack)."""
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def clip(self, q: np.ndarray) -> np.ndarray:
        """Return ``q`` clipped into the limits."""
        return np.clip(q, self.lower, self.upper)


class RobotModel:
    """Pinocchio kinematics and coal convex-hull geometry of the 6-DOF arm.

    Build with :meth:`load`.  ``model``/``data`` are the reduced pinocchio
    model; ``geometry`` holds one convex hull per collision link.  Not
    thread-safe: one ``data`` is shared by every call.
    """

    def __init__(self, model: pin.Model, geometry: pin.GeometryModel, gripper_opening: float) -> None:
        self.model = model
        self.data = model.createData()
        self.geometry = geometry
        self.gripper_opening = gripper_opening
        self.joint_names = tuple(JOINT_NAMES)
        self.limits = _planning_limits(model)
        self.real_limits = JointLimits(model.lowerPositionLimit.copy(), model.upperPositionLimit.copy(),
                                       model.velocityLimit.copy(), model.effortLimit.copy())
        """The URDF's limits (+-2 pi on joints 1, 4, 6): where the arm may physically be."""
        self.cache: dict[str, object] = {}
        """Derived data computed once per model by other modules (e.g. the sphere cover)."""
        self._frame_ids = {name: model.getFrameId(name) for name in TARGET_LINKS}
        # Fixed parent-joint placements, for batched numpy FK (see fk_batch).
        self._joint_placements = np.stack([model.jointPlacements[i].homogeneous for i in range(1, 7)])
        e_cos, e_sin, e_one = np.zeros((4, 4)), np.zeros((4, 4)), np.diag([0.0, 0.0, 1.0, 1.0])
        e_cos[0, 0] = e_cos[1, 1] = 1.0
        e_sin[1, 0], e_sin[0, 1] = 1.0, -1.0
        # M_i @ Rz(q) = cos(q) M_i e_cos + sin(q) M_i e_sin + M_i e_one, for each joint i.
        self._fk_terms = tuple(self._joint_placements @ e for e in (e_cos, e_sin, e_one))

    # ------------------------------------------------------------------ construction

    @staticmethod
    def load(urdf: str | None = None, package_dirs: Sequence[str] | None = None,
             gripper_opening: float = 0.0) -> RobotModel:
        """Build the arm model from a URDF (default: the sim's xArm6 with gripper).

        Args:
            urdf: URDF path; None for pybullet_data's ``xarm6_with_gripper.urdf``.
            package_dirs: where ``package://`` meshes resolve; defaults with ``urdf``.
            gripper_opening: drive-joint value the fingers are locked at, rad
                (0 = fully open, 0.85 = closed).

        Returns:
            The model with convex-hull geometry and the two TCP frames.
        """
        if urdf is None:
            urdf, dirs = default_urdf()
            package_dirs = dirs if package_dirs is None else package_dirs
        full, collision, _visual = pin.buildModelsFromUrdf(urdf, package_dirs=list(package_dirs or []))
        q_ref = pin.neutral(full)
        locked = []
        for name in GRIPPER_JOINTS:
            jid = full.getJointId(name)
            q_ref[full.joints[jid].idx_q] = gripper_opening
            locked.append(jid)
        model, geometry = pin.buildReducedModel(full, collision, locked, q_ref)
        _add_tcp_frames(model)
        _to_convex_hulls(geometry)
        return RobotModel(model, geometry, gripper_opening)

    # ------------------------------------------------------------------ kinematics

    def frame_id(self, target_link: str) -> int:
        """Return the frame id of ``target_link`` ('gripper_grasp_frame' or 'link_eef')."""
        try:
            return self._frame_ids[target_link]
        except KeyError:
            raise ValueError(f"unknown target link '{target_link}'; known: {', '.join(TARGET_LINKS)}") from None

    def fk(self, q: Sequence[float], target_link: str = GRASP_FRAME) -> np.ndarray:
        """Return the 4x4 pose link_base <- ``target_link`` at ``q`` (rad), metres."""
        fid = self.frame_id(target_link)
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[fid].homogeneous.copy()

    def fk_se3(self, q: np.ndarray, fid: int) -> pin.SE3:
        """Return the SE3 of frame ``fid`` at ``q`` (fast path for IK; no copy)."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, fid)

    def jacobian(self, q: np.ndarray, fid: int, frame: pin.ReferenceFrame = pin.LOCAL) -> np.ndarray:
        """Return the 6x6 frame Jacobian of ``fid`` at ``q`` (after FK), in ``frame``."""
        return pin.computeFrameJacobian(self.model, self.data, q, fid, frame)

    def fk_batch(self, qs: np.ndarray) -> np.ndarray:
        """Return joint placements for many configurations at once.

        All six arm joints revolve about their local z, so ``M_i @ Rz(q)`` is linear in
        ``(cos q, sin q, 1)``: every joint's local transform for every configuration comes from
        three precomputed matrices in one expression, then five batched products chain them.
        Few numpy calls matter more than flops for the small batches the planner checks.

        Args:
            qs: (N, 6) configurations, rad.

        Returns:
            (N, 6, 4, 4) transforms link_base <- joint i frame, metres.
        """
        qs = np.atleast_2d(qs)
        kc, ks, k1 = self._fk_terms
        local = np.cos(qs)[:, :, None, None] * kc + np.sin(qs)[:, :, None, None] * ks + k1
        out = np.empty_like(local)
        out[:, 0] = local[:, 0]
        for i in range(1, 6):
            np.matmul(out[:, i - 1], local[:, i], out=out[:, i])
        return out

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """Return a uniform configuration within the planning limits, rad."""
        return rng.uniform(self.limits.lower, self.limits.upper)


def unwrap_near(q: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Return ``q`` with each periodic joint moved by a multiple of 2 pi to the value nearest ``reference``.

    Args:
        q: (6,) configuration, rad (e.g. an IK answer wrapped into +-pi).
        reference: (6,) configuration to stay near (the previous waypoint, the start), rad.

    Returns:
        The same arm pose, continuous with ``reference`` (it may lie beyond +-pi).
    """
    q = np.asarray(q, dtype=float)
    turns = np.round((np.asarray(reference, dtype=float) - q) / (2 * np.pi))
    return np.where(PERIODIC, q + 2 * np.pi * turns, q)


def limits_around(robot: RobotModel, *qs: np.ndarray) -> JointLimits:
    """Return the planning limits widened to contain ``qs``, within the real (URDF) limits.

    A plan that starts at joint4 = 3.3 rad is made in [-pi, 3.3] for that joint: the arm moves
    continuously from where it is, instead of being clipped (a jump) or wrapped (a full turn).

    Args:
        robot: the arm model.
        qs: configurations the limits must contain (start, goal), rad.
    """
    lower, upper, real = robot.limits.lower.copy(), robot.limits.upper.copy(), robot.real_limits
    for q in qs:
        lower = np.minimum(lower, np.maximum(q, real.lower))
        upper = np.maximum(upper, np.minimum(q, real.upper))
    return JointLimits(lower, upper, robot.limits.velocity, robot.limits.effort)


def _planning_limits(model: pin.Model) -> JointLimits:
    lower = model.lowerPositionLimit.copy()
    upper = model.upperPositionLimit.copy()
    for i in _WRAPPED_JOINTS:
        lower[i] = max(lower[i], -np.pi)
        upper[i] = min(upper[i], np.pi)
    return JointLimits(lower, upper, model.velocityLimit.copy(), model.effortLimit.copy())


def _add_tcp_frames(model: pin.Model) -> None:
    flange = model.frames[model.getFrameId(LINK_EEF)]
    offset = pin.SE3(np.eye(3), np.array([0.0, 0.0, GRASP_FRAME_OFFSET]))
    model.addFrame(pin.Frame(EEF_FRAME, flange.parentJoint, model.getFrameId(LINK_EEF),
                             flange.placement, pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame(GRASP_FRAME, flange.parentJoint, model.getFrameId(LINK_EEF),
                             flange.placement * offset, pin.FrameType.OP_FRAME))


def _to_convex_hulls(geometry: pin.GeometryModel) -> None:
    """Replace each mesh by its convex hull (conservative; buildConvexRepresentation misses contacts)."""
    for g in geometry.geometryObjects:
        mesh = g.geometry
        if not isinstance(mesh, coal.BVHModelBase):
            continue
        mesh.buildConvexHull(True, "Qt")  # returns False in coal 3.0.3 but fills mesh.convex
        hull = mesh.convex
        hull.computeLocalAABB()
        g.geometry = hull
