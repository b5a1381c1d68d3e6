"""Grasp-quality trials for ``bench grasp``: sim clusters and a scripted IK executor (no planner).

One trial: a SimWorld holding one library object at a seeded pose, the arm
at ``table_stare``; the sim camera and the open3d perception give the
cluster; a grasping backend proposes grasps; the top-1 is carried out by IK
alone -- joint-space move to a pre-grasp ``APPROACH_DISTANCE`` back along the
approach, a straight approach in IK waypoints, close, a straight lift of
``LIFT`` m, a hold of ``HOLD`` s -- and the world's oracle decides (lifted by
at least SAFETY_HEIGHT and still touching the fingers after the hold).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from frida_bt.backends.jobs import poll_settled
from frida_bt.constants import APPROACH_DISTANCE
from frida_bt.errors import BackendError
from frida_bt.types import Cluster, Grasp, Trajectory

LIFT = 0.10
HOVER = 0.10
"""The transfer ends this far above the pre-grasp, then drops onto it, metres."""
HOLD = 2.0
JOINT_SPEED = 0.8
"""Scripted moves run at this joint speed, rad/s."""
WAYPOINTS = 8
"""IK waypoints per straight segment (approach, lift)."""
MAX_JUMP = 0.5
"""A joint step between consecutive straight-line waypoints larger than this is a wrist flip, rad."""
PERIODIC = (0, 3, 5)
REACH_RESTARTS = 3
RESTART_REACH = 0.2
AREA = {"x": (-0.12, 0.12), "y": (-0.50, -0.40)}
"""Where trial objects stand: in reach and in view of the camera at table_stare, metres."""


@dataclass
class Trial:
    """What one trial found."""

    kind: str
    cluster: Cluster | None
    grasp: Grasp | None
    held: bool
    reason: str
    grasp_ms: float = 0.0


def scene(kind: str, rng: np.random.Generator) -> dict[str, Any]:
    """Return a one-object scene spec at a seeded pose."""
    x, y = (float(rng.uniform(*AREA["x"])), float(rng.uniform(*AREA["y"])))
    yaw = float(rng.uniform(0.0, 2.0 * math.pi))
    return {"name": f"grasp_{kind}", "objects": [{"kind": kind, "x": x, "y": y, "yaw": yaw}],
            "distractors": {"count": [0, 0]}, "target": kind}


class HoldTrials:
    """Runs trials; keeps the robot model and IK solver across trials (they cost ~1 s to build)."""

    def __init__(self) -> None:
        from frida_bt.backends.motion.ik import IKSolver
        from frida_bt.backends.motion.robot_model import RobotModel

        self.robot = RobotModel.load()
        self.ik = IKSolver(self.robot)

    def reach(self, seed_q: np.ndarray, rng: np.random.Generator) -> Any:
        """Return a reach function for ``GpdGrasping(reach=...)``: IK of the grasp and its pre-grasp.

        1.0 when the pre-grasp solves from ``seed_q`` itself (the arm keeps its
        IK branch, so the scripted transfer stays short), RESTART_REACH when only
        a random restart finds it (another branch: a long, risky joint sweep), 0
        when it does not solve or the grasp is a wrist flip away from it.
        """
        from frida_bt.backends.motion.ik import IKOptions

        quick = IKOptions(restarts=REACH_RESTARTS)

        def reach(poses: np.ndarray) -> np.ndarray:
            out = np.zeros(len(poses))
            for i, pose in enumerate(poses):  # IK is sequential by nature: one seeded descent per pose
                pre = pose.copy()
                pre[:3, 3] -= APPROACH_DISTANCE * pose[:3, 2]
                a = self.ik.solve(pre, seed_q, rng=rng, options=quick)
                if not a.success:
                    continue
                b = self.ik.solve(pose, a.q, rng=rng, options=quick)
                if b.success and np.abs(_unwrap(b.q, a.q) - a.q).max() <= 2.0 * MAX_JUMP:
                    out[i] = 1.0 if a.attempts == 1 else RESTART_REACH
            return out

        return reach

    def cluster(self, world: Any, kind: str, seed: int) -> Cluster:
        """Detect ``kind`` and cluster it with the open3d perception backend."""
        from frida_bt.backends.perception.camera_perception import CameraPerception

        per = CameraPerception(world.camera, world.detector, rng=np.random.default_rng(seed))
        detection = _run(world, per.detect(kind))
        return _run(world, per.pick_cloud(kind, detection.point))

    def trial(self, kind: str, seed: int, propose: Any) -> Trial:
        """Run one trial; ``propose(cluster) -> tuple[Grasp, ...]`` is the grasping under test."""
        from frida_bt.backends.sim.world import SimConfig, SimWorld

        rng = np.random.default_rng(seed)
        with SimWorld(SimConfig(scene=scene(kind, rng), seed=seed)) as world:
            try:
                cluster = self.cluster(world, kind, seed)
            except BackendError as e:
                return Trial(kind, None, None, False, f"perception: {e.failure.code}")
            start = time.perf_counter()
            try:
                grasps = propose(cluster)
            except BackendError as e:
                return Trial(kind, cluster, None, False, f"grasping: {e.failure.code}")
            ms = 1e3 * (time.perf_counter() - start)
            reason = self.execute(world, grasps[0], rng)
            held = reason == "held"
            return Trial(kind, cluster, grasps[0], held, reason, ms)

    def execute(self, world: Any, grasp: Grasp, rng: np.random.Generator) -> str:
        """Carry out ``grasp`` by IK; return 'held' or why not."""
        target = grasp.pose.matrix()
        approach = target[:3, 2]
        pre = target.copy()
        pre[:3, 3] -= APPROACH_DISTANCE * approach
        q_now = np.asarray(world.arm.joints())
        # The pre-grasp first (seeded from the current joints, as the reach check
        # does), then a hover pose straight above it: joint space to the hover,
        # clear of the object and the table, then down to the pre-grasp.
        q_pre = self._solve(pre, q_now, rng)
        if q_pre is None:
            return "ik: pre-grasp"
        hover = pre.copy()
        hover[2, 3] += HOVER
        q_hover = self._solve(hover, q_pre, rng)
        if q_hover is None:
            return "ik: hover"
        transfer = [q_now, q_hover, q_pre]
        down = self._line(pre, target, q_pre, rng) or self._direct(target, q_pre, rng)
        if down is None:
            return "ik: approach"
        lifted = target.copy()
        lifted[2, 3] += LIFT
        up = self._line(target, lifted, down[-1], rng) or self._direct(lifted, down[-1], rng)
        if up is None:
            return "ik: lift"
        for what, path in (("transfer", transfer), ("approach", down)):
            error = self._move(world, np.asarray(path))
            if error:
                hits = ",".join(sorted(world.monitor.arm_collisions))
                return f"{what}: {error}" + (f" [{hits}]" if hits else "")
        _run(world, world.gripper.close())
        self._move(world, np.asarray(up))  # a blocked lift still leaves the oracle to judge
        world.run_for(HOLD)
        oracle = world.oracle()
        if oracle["lifted"] and oracle["held"] and oracle["held_for_s"] >= HOLD - 0.05:
            return "held"
        return "dropped" if oracle["lift_height"] > 0.01 else "not lifted"

    def _solve(self, pose: np.ndarray, seed: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
        result = self.ik.solve(pose, seed, rng=rng)
        return _unwrap(result.q, seed) if result.success else None

    def _line(self, a: np.ndarray, b: np.ndarray, seed: np.ndarray, rng: np.random.Generator,
              steps: int = WAYPOINTS) -> list[np.ndarray] | None:
        """IK waypoints along the straight line a -> b (orientation slerped), each seeded by the last."""
        qa, qb = _quat(a[:3, :3]), _quat(b[:3, :3])
        path, q = [seed], seed
        for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
            pose = np.eye(4)
            pose[:3, :3] = _rot(_slerp(qa, qb, s))
            pose[:3, 3] = (1.0 - s) * a[:3, 3] + s * b[:3, 3]
            nxt = self._solve(pose, q, rng)
            if nxt is None or np.abs(nxt - q).max() > MAX_JUMP:
                return None
            path.append(nxt)
            q = nxt
        return path

    def _direct(self, pose: np.ndarray, seed: np.ndarray, rng: np.random.Generator) -> list[np.ndarray] | None:
        """Fallback when a waypoint fails near a singularity: IK of the end alone, if it is close in joints."""
        q = self._solve(pose, seed, rng)
        if q is None or np.abs(q - seed).max() > 2.0 * MAX_JUMP:
            return None
        return [seed, q]

    def _move(self, world: Any, path: np.ndarray) -> str:
        """Track a joint path at JOINT_SPEED (linear segments, rest at the ends); return '' or the error code."""
        traj = _trajectory(path, world.arm.joints())
        try:
            _run(world, world.arm.execute(traj))
        except BackendError as e:
            return f"{e.failure.code} ({e.failure.message})"
        return ""


def _quat(r: np.ndarray) -> np.ndarray:
    from frida_bt.types import Pose

    m = np.eye(4)
    m[:3, :3] = r
    return np.asarray(Pose.from_matrix(m).orientation)


def _rot(q: np.ndarray) -> np.ndarray:
    from frida_bt.types import Pose

    x, y, z, w = (float(c) for c in q)
    return Pose((0.0, 0.0, 0.0), (x, y, z, w)).matrix()[:3, :3]


def _slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """Spherical interpolation of unit xyzw quaternions."""
    dot = float(a @ b)
    if dot < 0.0:
        b, dot = -b, -dot
    if dot > 0.9995:
        out = a + s * (b - a)
        return out / np.linalg.norm(out)
    theta = math.acos(dot)
    return (math.sin((1 - s) * theta) * a + math.sin(s * theta) * b) / math.sin(theta)


def _unwrap(q: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Shift the +-2 pi joints (1, 4, 6) by whole turns to the value nearest ``near`` (IK wraps to +-pi)."""
    out = np.asarray(q, dtype=float).copy()
    for j in PERIODIC:
        out[j] += 2.0 * math.pi * round((near[j] - out[j]) / (2.0 * math.pi))
        out[j] = float(np.clip(out[j], -2.0 * math.pi, 2.0 * math.pi))
    return out


def _trajectory(path: np.ndarray, start: Any, dt: float = 1.0 / 120.0) -> Trajectory:
    """Linear joint path through ``path`` (first waypoint replaced by the measured start)."""
    path = np.asarray(path, dtype=float).copy()
    path[0] = np.asarray(start, dtype=float)
    seg = np.maximum(np.abs(np.diff(path, axis=0)).max(axis=1) / JOINT_SPEED, 0.05)
    knots = np.concatenate([[0.0], np.cumsum(seg)])
    times = np.arange(0.0, knots[-1] + dt, dt)
    positions = np.stack([np.interp(times, knots, path[:, j]) for j in range(6)], axis=1)
    velocities = np.gradient(positions, times, axis=0) if len(times) > 1 else np.zeros_like(positions)
    velocities[-1] = 0.0
    return Trajectory(times=times, positions=positions, velocities=velocities)


def _run(world: Any, job: Any, limit: float = 30.0) -> Any:
    """Poll ``job`` once per control period while stepping the world; return its value or raise."""
    waited = 0.0
    while True:
        status = poll_settled(job)  # a compute Job (detect, cluster) finishes without spinning
        if status.value == "SUCCEEDED":
            return job.result()
        if status.value in ("FAILED", "CANCELED"):
            raise BackendError(job.failure.kind, job.failure.code, job.failure.message)
        if waited > limit:
            job.cancel()
            raise BackendError(job.failure.kind, job.failure.code, "bench step timed out")
        waited += world.step(world.control_period)


__all__ = ["HoldTrials", "Trial", "scene"]
