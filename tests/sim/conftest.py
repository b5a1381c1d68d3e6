"""Helpers for the sim tests: scripted arm motion with a small damped-least-squares IK.

The IK lives here on purpose: the package's IK is the motion backend's
(pinocchio).  This one runs on a kinematic copy of the robot in a second
pybullet client, so it never disturbs the world it plans for.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import poll_settled
from frida_bt.constants import GRASP_FRAME_OFFSET
from frida_bt.types import Trajectory

pytestmark = pytest.mark.sim


def _rotvec(r: np.ndarray) -> np.ndarray:
    angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))
    if angle < 1e-9:
        return np.zeros(3)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (2.0 * math.sin(angle))
    return axis * angle


_SEEDS = [np.radians([-90.0, j2, j3, j4, j5, 0.0]) for j2 in (-30.0, 0.0, 30.0) for j3 in (-90.0, -45.0)
          for j4, j5 in ((0.0, 45.0), (0.0, 90.0), (180.0, -60.0))]
"""Restart seeds for the IK: the arm facing the table (joint1 = -90 deg), elbow up."""


class Scripted:
    """Drive a SimWorld's arm and gripper with scripted motions (no planner)."""

    def __init__(self, world: Any) -> None:
        import pybullet as p

        self.world = world
        self.p = p
        self._kin = p.connect(p.DIRECT)
        self._body = p.loadURDF(world.urdf_path, useFixedBase=True, physicsClientId=self._kin)
        self._movable = [j for j in range(p.getNumJoints(self._body, physicsClientId=self._kin))
                         if p.getJointInfo(self._body, j, physicsClientId=self._kin)[2] != p.JOINT_FIXED]
        self._limits = np.array(world.robot.joint_limits)

    def close(self) -> None:
        """Drop the kinematic copy."""
        self.p.disconnect(physicsClientId=self._kin)

    # ------------------------------------------------------------------ kinematics

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Return link_base <- gripper_grasp_frame at joints ``q``."""
        for j, v in zip(range(1, 7), q):
            self.p.resetJointState(self._body, j, float(v), physicsClientId=self._kin)
        s = self.p.getLinkState(self._body, 7, computeForwardKinematics=True, physicsClientId=self._kin)
        m = np.eye(4)
        m[:3, :3] = np.array(self.p.getMatrixFromQuaternion(s[5])).reshape(3, 3)
        m[:3, 3] = s[4]
        return m @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, GRASP_FRAME_OFFSET], [0, 0, 0, 1.0]])

    def ik(self, target: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """Return joints putting gripper_grasp_frame at ``target``, nearest ``seed`` among a few restarts."""
        solutions = []
        for start in [np.asarray(seed, dtype=float), *_SEEDS]:
            q = self._dls(target, start)
            if q is not None:
                solutions.append(q)
                if np.abs(q - seed).max() < 1.0:
                    break
        if not solutions:
            raise AssertionError(f"scripted IK did not converge for target {target[:3, 3]}")
        return min(solutions, key=lambda q: float(np.abs(q - seed).max()))

    def ik_all(self, target: np.ndarray, seed: np.ndarray) -> list[np.ndarray]:
        """Return every distinct IK solution of ``target`` found from ``seed`` and the restart seeds."""
        out: list[np.ndarray] = []
        for start in [np.asarray(seed, dtype=float), *_SEEDS]:
            q = self._dls(target, start)
            if q is not None and all(np.abs(q - o).max() > 0.05 for o in out):
                out.append(q)
        return out

    def _dls(self, target: np.ndarray, start: np.ndarray, iterations: int = 100) -> np.ndarray | None:
        q = start.copy()
        for _ in range(iterations):
            current = self.fk(q)
            err = np.concatenate([target[:3, 3] - current[:3, 3], current[:3, :3] @ _rotvec(
                current[:3, :3].T @ target[:3, :3])])
            if np.linalg.norm(err[:3]) < 1e-4 and np.linalg.norm(err[3:]) < 1e-3:
                return q
            full = [float(v) for v in q] + [0.0] * (len(self._movable) - 6)
            lin, ang = self.p.calculateJacobian(self._body, 7, [0.0, 0.0, GRASP_FRAME_OFFSET], full,
                                                [0.0] * len(full), [0.0] * len(full), physicsClientId=self._kin)
            jac = np.vstack([np.array(lin)[:, :6], np.array(ang)[:, :6]])
            dq = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
            q = np.clip(q + np.clip(dq, -0.3, 0.3), self._limits[:, 0], self._limits[:, 1])
        return None

    # ------------------------------------------------------------------ motion

    def run(self, job: Any, timeout: float = 10.0) -> JobStatus:
        """Step the world until ``job`` finishes; return its status."""
        end = self.world.now + timeout
        status = poll_settled(job)
        while status is JobStatus.RUNNING and self.world.now < end:
            self.world.step(self.world.control_period)
            status = poll_settled(job)
        return status

    def move_joints(self, goal: np.ndarray, duration: float = 2.0) -> JobStatus:
        """Move in joint space to ``goal`` with a quintic time scaling."""
        return self.run(self.world.arm.execute(joint_path([np.array(self.world.arm.joints()), goal], duration)))

    def move_pose(self, target: np.ndarray, duration: float = 2.0) -> JobStatus:
        """Move in joint space to the IK solution of ``target`` seeded from the current joints."""
        return self.move_joints(self.ik(target, np.array(self.world.arm.joints())), duration)

    def move_line(self, target: np.ndarray, duration: float = 1.5, waypoints: int = 10) -> JobStatus:
        """Move gripper_grasp_frame on a straight line to ``target`` (orientation kept)."""
        path = self._line_path(np.array(self.world.arm.joints()), target, waypoints)
        return self.run(self.world.arm.execute(joint_path(path, duration)))

    def _line_path(self, q: np.ndarray, target: np.ndarray, waypoints: int = 10) -> list[np.ndarray]:
        start = self.fk(q)
        path = [q]
        for s in np.linspace(0.0, 1.0, waypoints + 1)[1:]:
            pose = target.copy()
            pose[:3, 3] = (1 - s) * start[:3, 3] + s * target[:3, 3]
            path.append(self.ik(pose, path[-1]))
            if np.abs(path[-1] - path[-2]).max() > 0.5:
                raise AssertionError(f"scripted line jumps in joint space near {pose[:3, 3]}")
        return path

    # ------------------------------------------------------------------ scripted grasps

    def grasp_pose(self, name: str) -> np.ndarray:
        """Return a grasp for object ``name`` by its library grasp style ('side', 'top', 'flat', 'rim')."""
        obj = self.world.objects[name]
        spec, m = obj.spec, obj.pose().matrix()
        top = self.world.table.top_z
        centre = m[:3, 3]
        radial = np.array([centre[0], centre[1], 0.0]) / math.hypot(centre[0], centre[1])
        up = np.array([0.0, 0.0, 1.0])
        # Fingertips reach ~2.5 cm past the grasp frame: keep it 2.8 cm above the table.
        low = top + 0.028
        if spec.grasp == "side":
            return grasp_frame((centre[0], centre[1], top + min(spec.height / 2, 0.09)), radial, np.cross(up, radial))
        closing = m[:3, 1] if spec.shape == "box" else np.cross(up, radial)
        if spec.grasp == "top":
            return grasp_frame((centre[0], centre[1], max(top + spec.height - 0.03, low)), -up, closing)
        if spec.grasp == "flat":
            handle = (m @ np.array([*spec.parts[0].position, 1.0]))[:3]
            return grasp_frame((handle[0], handle[1], low), -up, closing)
        rim = centre - (spec.dimensions[0] - 0.0025) * radial  # the near rim, fingers across the wall
        return grasp_frame((rim[0], rim[1], top + spec.height - 0.015), -up, -radial)

    def pick(self, name: str, lift: float = 0.12) -> list[JobStatus]:
        """Approach from 10 cm back along the approach, close, and lift straight up; return the statuses.

        It takes the grasp as given, or when no hover pose above it leads down without
        a joint limit, its twin turned 180 deg about the approach (the same grasp for
        a parallel gripper); among hover solutions, the one nearest the current joints.
        """
        q = np.array(self.world.arm.joints())
        plans = [self._plan(flip(self.grasp_pose(name), turn), lift) for turn in (False, True)]
        solved = []
        for i, plan in enumerate(plans):
            for q_high in self.ik_all(plan[0], q):
                try:
                    self._line_path(q_high, plan[1])  # a hover whose descent hits a joint limit is no use
                except AssertionError:
                    continue
                solved.append((float(np.abs(q_high - q).max()), i, q_high))
            if solved:
                break  # the grasp as given when it works; its twin only when it does not
        if not solved:
            raise AssertionError(f"no reachable hover pose for {name}")
        _, best, q_high = min(solved, key=lambda s: s[0])
        high, pre, grasp, up = plans[best]
        return [self.move_joints(q_high, 2.0), self.move_line(pre, 1.0), self.move_line(grasp, 1.5),
                self.close_gripper(), self.move_line(up, 1.5)]

    @staticmethod
    def _plan(grasp: np.ndarray, lift: float) -> tuple[np.ndarray, ...]:
        pre = grasp.copy()
        pre[:3, 3] -= 0.10 * grasp[:3, 2]
        high = pre.copy()
        high[2, 3] += 0.15
        up = grasp.copy()
        up[2, 3] += lift
        return high, pre, grasp, up

    def close_gripper(self) -> JobStatus:
        """Close and wait until the fingers stall."""
        return self.run(self.world.gripper.close())

    def open_gripper(self) -> JobStatus:
        """Open and wait."""
        return self.run(self.world.gripper.open())


def joint_path(points: list[np.ndarray], duration: float, rate: float = 240.0) -> Trajectory:
    """Return a dense trajectory through ``points`` with a quintic time scaling of the path parameter."""
    pts = np.array(points, dtype=float)
    seg = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    seg = seg / seg[-1] if seg[-1] > 0 else np.linspace(0.0, 1.0, len(pts))
    t = np.linspace(0.0, duration, max(2, int(duration * rate) + 1))
    tau = t / duration
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    pos = np.stack([np.interp(s, seg, pts[:, i]) for i in range(6)], axis=1)
    slope = np.stack([np.gradient(pts[:, i], seg) if len(pts) > 2 else np.full(len(pts), pts[-1, i] - pts[0, i])
                      for i in range(6)], axis=1)
    vel = np.stack([np.interp(s, seg, slope[:, i]) for i in range(6)], axis=1) * ds[:, None]
    return Trajectory(times=t, positions=pos, velocities=vel)


def flip(pose: np.ndarray, turn: bool = True) -> np.ndarray:
    """Return ``pose`` turned 180 deg about its own z axis (when ``turn``)."""
    return pose @ np.diag([-1.0, -1.0, 1.0, 1.0]) if turn else pose


def grasp_frame(position: tuple[float, float, float], approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    """Return a grasp-frame transform: +z along ``approach``, +y along ``closing``."""
    z = approach / np.linalg.norm(approach)
    y = closing - (closing @ z) * z
    y = y / np.linalg.norm(y)
    m = np.eye(4)
    m[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    m[:3, 3] = position
    return m


@pytest.fixture
def scripted() -> Iterator[Callable[[Any], Scripted]]:
    """Factory: ``scripted(world)`` gives a Scripted driver, closed after the test."""
    made: list[Scripted] = []

    def make(world: Any) -> Scripted:
        made.append(Scripted(world))
        return made[-1]

    yield make
    for s in made:
        s.close()


def random_urdf_scene(tmp_path: Any, number: str, label: str, placement: str = "") -> Any:
    """Write a scene of ``random_urdfs/<number>`` alone on the table, labelled ``label`` (as the object-set
    bench writes it; ``placement`` adds flow-style keys such as ``", x: 0.0, yaw: 1.0"``) and return its path."""
    from pathlib import Path

    from frida_bt.backends.sim.robot import pybullet_data_path

    urdf = Path(pybullet_data_path()) / "random_urdfs" / number / f"{number}.urdf"
    scene = Path(tmp_path) / f"{label}.yaml"
    scene.write_text(f"name: {label}\nobjects:\n  - {{kind: urdf, path: {urdf}, label: {label}{placement}}}\n"
                     f"target: {label}\n")
    return scene


def pick_alone(tmp_path: Any, number: str, label: str, seed: int = 3000) -> Any:
    """Run trees/pick.yaml on ``random_urdfs/<number>`` alone on the table, laid out as the object-set
    bench lays it out for ``seed``; assert a clean pick (lifted, held, nothing touched) and return the result."""
    from pathlib import Path

    from frida_bt.runtime import run

    scene = random_urdf_scene(tmp_path, number, label)
    trees = Path(__file__).resolve().parents[2] / "trees"
    result = run(trees / "pick.yaml", {"object": label}, backends="sim", scene=str(scene), seed=seed)
    assert result.status == "SUCCESS", result.failure
    oracle = result.oracle
    assert oracle is not None and oracle["lifted"] and oracle["held"]
    assert oracle["clean"] and oracle["knocked_over"] == [] and oracle["arm_collisions"] == []
    return result
