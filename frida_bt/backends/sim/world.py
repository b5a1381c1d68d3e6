"""SimWorld: the pybullet world that the sim backends share (arm, gripper, camera, detector, scene).

The runtime ticks the tree, then calls ``world.step(world.control_period)``;
physics runs at 240 Hz and the arm's trajectory tracking at that rate.  The
world is the only owner of the pybullet client.  Frames: link_base is the
world frame; the table lies along -y of it (where joint1 = -90 deg faces, as
on FRIDA); ``base_link`` is FRIDA's mobile base frame.

    world = SimWorld(SimConfig(scene="default", seed=0))
    world.arm.execute(trajectory); world.step(world.control_period)
    frame = world.camera.capture(); world.detector.detect(frame, "bottle")
    world.oracle()
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from frida_bt.backends.jobs import COMPUTE
from frida_bt.constants import LINK_EEF
from frida_bt.errors import UsageError
from frida_bt.types import Pose

from . import heap, oracles
from .camera import CameraNoise, SimCamera
from .detector import DetectorNoise, SimDetector
from .furniture import Shelf, Table, build_floor, build_mobile_base, build_shelf, build_table
from .geometry import pose_transform, rpy_matrix, transform
from .gripper import SimGripper
from .objects import SimObject, spawn
from .particles import Particles, ParticleSpec
from .render_process import RENDERER, Image, body_states, render_image
from .robot import SimArm, load_robot, pybullet_data_path
from .scenes import Layout, generate

PHYSICS_HZ = 240
CONTROL_PERIOD = 5 / PHYSICS_HZ
"""Seconds of physics per runtime tick (about 21 ms)."""
SETTLE_TIME = 0.3
"""Seconds of physics run at load so objects come to rest before t = 0 (at least this long)."""
SETTLE_MAX_TIME = 3.0
"""Seconds of physics at most at load: an object still moving after ``SETTLE_TIME`` is run on, in
``SETTLE_CHUNK`` steps, until every object is at rest (``REST_SPEED``, ``REST_SPIN``) or this passes.
A body set down upright in its file's frame that does not rest on that face tips and rocks for a
second or more (random_urdfs/121: 20 mm and 14 deg between 0.3 s and 0.7 s); the first look saw it
where it was tipping from, and every grasp closed beside it."""
SETTLE_CHUNK = 24
REST_SPEED = 0.005
"""An object moving slower than this, m/s, and turning slower than ``REST_SPIN``, rad/s, is at rest."""
REST_SPIN = 0.05
HELD_STEP_SHARE = 4.0
"""While compute holds physics, a step leaves the worker this many seconds of GIL per second the
stepping thread was on a CPU since its previous step (the worker's share is 4/5 or more)."""
MONITOR_EVERY = 4
"""Physics steps between oracle contact checks (60 Hz is enough to see a collision)."""
BASE_LINK_FROM_LINK_BASE = np.linalg.inv(transform((0.041, -0.004, 0.521), rpy_matrix(0.0, 0.0, math.pi / 2)))
"""link_base <- base_link: FRIDA mounts xarm_base at (0.041, -0.004, 0.521) from base_link, yaw +90 deg."""


@dataclass
class SimConfig:
    """How to build a SimWorld."""

    scene: str | dict[str, Any] | Path | Layout = "default"
    """A packaged scene name, a YAML path, a parsed spec, or a world's layout (built as it is)."""
    seed: int = 0
    gui: bool = False
    camera_width: int = 640
    camera_height: int = 480
    camera_noise: CameraNoise = field(default_factory=CameraNoise)
    detector_noise: DetectorNoise = field(default_factory=DetectorNoise)
    target: str | None = None
    """The object the oracle judges; default the scene's ``target``."""
    control_period: float = CONTROL_PERIOD
    settle: bool = True
    """Let the objects come to rest before t = 0; a render replica (render_process) does not, as its
    bodies are put where the world's are before every frame."""


class SimWorld:
    """The simulated world: physics, the arm and its gripper and camera, furniture and objects."""

    def __init__(self, config: SimConfig | None = None) -> None:
        import pybullet

        self.config = config or SimConfig()
        self.p = pybullet
        self.client = self._connect(self.config.gui)
        self.control_period = self.config.control_period
        self.physics_dt = 1.0 / PHYSICS_HZ
        self.urdf_path = str(Path(pybullet_data_path()) / "xarm" / "xarm6_with_gripper.urdf")
        self.package_dirs = [str(Path(pybullet_data_path()) / "xarm")]
        self._populate(self.config.scene, self.config.seed)

    def reset(self, scene: str | dict[str, Any] | Path | Layout | None = None, seed: int | None = None) -> None:
        """Rebuild the world for another scene and/or seed in the same physics client (t = 0 again).

        ``arm``, ``gripper``, ``camera``, ``detector`` and ``objects`` are new objects afterwards.
        """
        self.p.resetSimulation(physicsClientId=self.client)
        self._physics_settings(self.client)
        self._populate(self.config.scene if scene is None else scene, self.config.seed if seed is None else seed)

    def _populate(self, scene: str | dict[str, Any] | Path | Layout, seed: int) -> None:
        self.now = 0.0
        self._steps = 0
        self._mark_stepped()  # when the last step returned, wall and this thread's CPU time (held steps)
        self._scene = (scene, seed)
        # a layout (a render replica's, from its world) was checked and drawn where it was made
        self.layout: Layout = scene if isinstance(scene, Layout) else generate(scene, seed)
        self.target = self.config.target or self.layout.target
        rng = np.random.default_rng(seed)
        self._build()
        self.arm = SimArm(self.p, self.client, self.robot, lambda: self.now, self.physics_dt)
        self.gripper = SimGripper(self.p, self.client, self.robot, lambda: self.now)
        self.camera = SimCamera(self.p, self.client, lambda: self.arm.link_matrix(LINK_EEF), self.robot.body,
                                lambda: self.now, self.config.camera_width, self.config.camera_height,
                                self.config.camera_noise, np.random.default_rng(rng.integers(2**32)),
                                renderer=self._render)
        self.detector = SimDetector(self.camera, self._labels, self.config.detector_noise,
                                    np.random.default_rng(rng.integers(2**32)))
        self.attached: set[str] = set()
        self._welds: dict[str, int] = {}
        self.arm.reset(self.layout.robot)
        self.gripper.reset()
        self._settle()
        self.monitor = oracles.Monitor(self)

    # ------------------------------------------------------------------ building

    def _connect(self, gui: bool) -> int:
        p = self.p
        if gui and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
            raise UsageError("--gui needs a display (DISPLAY is not set); run without --gui")
        client = p.connect(p.GUI if gui else p.DIRECT)
        if client < 0:
            raise UsageError("pybullet could not open a GUI window (is there a display?); run without --gui")
        self._physics_settings(client)
        if gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=client)
            p.resetDebugVisualizerCamera(1.4, 150, -30, [0, -0.4, 0], physicsClientId=client)
        return int(client)

    def _physics_settings(self, client: int) -> None:
        self.p.setGravity(0, 0, -9.81, physicsClientId=client)
        self.p.setTimeStep(1.0 / PHYSICS_HZ, physicsClientId=client)

    def _build(self) -> None:
        lay = self.layout
        self.robot = load_robot(self.client, self.p)
        t = lay.table
        self.table: Table = build_table(self.p, self.client, tuple(t["centre"]), tuple(t["size"]), float(t["top_z"]))
        s = lay.shelf
        self.shelf: Shelf | None = None if not s else build_shelf(
            self.p, self.client, tuple(s["centre"]), tuple(s["size"]), tuple(s["levels"]), float(s["height"]))
        self.mobile_base = build_mobile_base(self.p, self.client)
        self.floor = build_floor(self.p, self.client, self.table.top_z)
        self.objects: dict[str, SimObject] = {}
        for placed in lay.objects:
            pose = Pose(placed.position, (0.0, 0.0, math.sin(placed.yaw / 2), math.cos(placed.yaw / 2)))
            self.objects[placed.name] = spawn(self.p, self.client, placed.name, placed.spec, pose)
        self._names: dict[int, str] | None = None
        self.particles: Particles | None = None
        if lay.particles:
            spec = ParticleSpec(**lay.particles)
            if spec.container not in self.objects:
                raise UsageError(f"scene '{lay.name}': particles go into '{spec.container}', which is not in it")
            self.particles = Particles(self.p, self.client, spec, self.objects[spec.container])

    def _settle(self) -> None:
        if self.config.settle:
            self._settle_steps(int(SETTLE_TIME * PHYSICS_HZ))
            for _ in range(int((SETTLE_MAX_TIME - SETTLE_TIME) * PHYSICS_HZ) // SETTLE_CHUNK):
                if self._at_rest():
                    break
                self._settle_steps(SETTLE_CHUNK)
        self.rest_bottom = {n: o.bottom_z() for n, o in self.objects.items()}
        self.rest_orientation = {n: o.pose().orientation for n, o in self.objects.items()}

    def _settle_steps(self, count: int) -> None:
        for _ in range(count):
            self.arm.apply()
            self.p.stepSimulation(physicsClientId=self.client)

    def _at_rest(self) -> bool:
        """Return whether every object moves slower than ``REST_SPEED`` and turns slower than ``REST_SPIN``."""
        return all(lin <= REST_SPEED and ang <= REST_SPIN for lin, ang in (o.velocity() for o in self.objects.values()))

    # ------------------------------------------------------------------ time

    def step(self, dt: float) -> float:
        """Advance physics by ``dt`` rounded to whole 240 Hz steps (at least one); return the time advanced.

        While a compute Job is out (started, its result not yet polled) physics stands still and
        this returns 0: compute takes no sim time (``jobs.ComputeWorker``), so a host that steps
        the world at its own rate sees the same physics however long planning takes.  Such a
        step waits for the worker (:data:`HELD_STEP_SHARE`) just long enough that the calling
        thread has, since the previous step, been off a CPU at least 4 times as long as on one.
        A host that ticks and steps in a tight loop would otherwise hold the GIL nearly all the
        time and slow the worker several-fold (measured: a grasp search 0.8 s -> 4.3 s, near the
        search's wall-time budget), spinning thousands of ticks per compute Job; a host that
        sleeps to its own rate between ticks has given the worker that time already and does
        not wait, so its tick keeps its rate.
        """
        if COMPUTE.holding():
            COMPUTE.wait(self._held_wait(dt))
            self._mark_stepped()
            return 0.0
        n = max(1, int(round(dt * PHYSICS_HZ)))
        for _ in range(n):
            self.arm.apply()
            self.p.stepSimulation(physicsClientId=self.client)
            self._steps += 1
            self.now = self._steps * self.physics_dt
            if self._steps % MONITOR_EVERY == 0:
                self.monitor.update()
        self._mark_stepped()
        return n * self.physics_dt

    def _mark_stepped(self) -> None:
        self._stepped_at, self._stepped_cpu = time.perf_counter(), time.thread_time()

    def _held_wait(self, dt: float) -> float:
        """Seconds a held step waits for the worker: the caller's CPU time since the last step, 4 times
        over, less the time it already spent off a CPU (sleeping or queued) since then; at most ``dt``."""
        busy = max(0.0, time.thread_time() - self._stepped_cpu)  # 0 if another thread marked the last step
        idle = (time.perf_counter() - self._stepped_at) - busy
        return min(dt, max(0.0, HELD_STEP_SHARE * busy - idle))

    @property
    def physics_steps(self) -> int:
        """240 Hz physics steps since t = 0."""
        return self._steps

    def run_for(self, seconds: float) -> None:
        """Step the world for ``seconds`` (tests and scripted sequences)."""
        self.step(seconds)

    def _render(self, width: int, height: int, view: list[float], projection: Any) -> Image:
        """A camera image; in the compute worker from the compute child's replica, whose image is the same.

        pybullet keeps the GIL while it renders (about 50 ms a frame): in the worker that
        would stop the host's tick thread as long (``render_process``).
        """
        if COMPUTE.running_here():
            return RENDERER.render(self._scene, self.layout, body_states(self.p, self.client), width, height, view,
                                   projection)
        return render_image(self.p, self.client, width, height, view, projection)

    # ------------------------------------------------------------------ frames and state

    def tcp_pose(self) -> Pose:
        """Return gripper_grasp_frame in link_base."""
        return self.arm.link_pose("gripper_grasp_frame")

    def frame_pose(self, frame: str) -> Pose:
        """Return a named frame in link_base: link_base, base_link, link_eef, gripper_grasp_frame, camera_optical."""
        if frame == "link_base":
            return Pose((0.0, 0.0, 0.0))
        if frame == "base_link":
            return Pose.from_matrix(BASE_LINK_FROM_LINK_BASE)
        if frame == "link_eef":
            return self.arm.link_pose(LINK_EEF)
        if frame == "camera_optical":
            return Pose.from_matrix(self.camera.pose_matrix())
        return self.arm.link_pose(frame)

    def body_names(self) -> dict[int, str]:
        """Return {body id: name} of everything but the robot (objects, 'table', 'shelf', particles)."""
        if self._names is not None:
            return self._names
        names = {o.body_id: n for n, o in self.objects.items()}
        names[self.table.body_id] = "table"
        names[self.mobile_base] = "mobile_base"
        names[self.floor] = "floor"
        if self.shelf is not None:
            names[self.shelf.body_id] = "shelf"
        if self.particles is not None:
            names.update({b: f"particle_{i}" for i, b in enumerate(self.particles.bodies)})
        self._names = names
        return names

    def robot_link_name(self, index: int) -> str:
        """Return the URDF link name of a robot link index."""
        for name, i in self.robot.link_index.items():
            if i == index:
                return name
        return str(index)

    def _labels(self) -> dict[int, str]:
        return {o.body_id: o.label for o in self.objects.values()}

    def tcp_force(self) -> float:
        """Return the upward contact force (N) that non-robot bodies push on the gripper with."""
        total = 0.0
        gripper_links = {self.robot.eef_link, *self.robot.finger_links}
        for c in self.p.getContactPoints(bodyA=self.robot.body, physicsClientId=self.client):
            if c[3] in gripper_links and c[2] != self.robot.body:
                total += float(c[7][2]) * float(c[9])  # contactNormalOnB points from B towards A (us)
        return total

    # ------------------------------------------------------------------ attach bookkeeping

    def attach(self, name: str, weld: bool = False) -> None:
        """Record ``name`` as attached to the gripper; ``weld`` also fixes it there (a debugging crutch)."""
        self.attached.add(name)
        if weld and name not in self._welds:
            # Constraint frames are relative to the link's centre of mass, not its URDF frame.
            com = self.p.getLinkState(self.robot.body, self.robot.eef_link, computeForwardKinematics=True,
                                      physicsClientId=self.client)
            obj = self.objects[name]
            rel = Pose.from_matrix(np.linalg.inv(pose_transform(com[0], com[1])) @ obj.pose().matrix())
            self._welds[name] = self.p.createConstraint(
                self.robot.body, self.robot.eef_link, obj.body_id, -1, self.p.JOINT_FIXED, [0, 0, 0],
                rel.position, [0, 0, 0], rel.orientation, physicsClientId=self.client)

    def detach(self, name: str) -> None:
        """Forget that ``name`` is attached; release a weld."""
        self.attached.discard(name)
        if name in self._welds:
            self.p.removeConstraint(self._welds.pop(name), physicsClientId=self.client)

    # ------------------------------------------------------------------ oracles

    def pour_counts(self) -> dict[str, Any]:
        """Return particle counts: in the bowl, still in the source container, spilled, and the ratio."""
        if self.particles is None:
            return {}
        total = len(self.particles.bodies)
        source = self.objects[self.particles.spec.container]
        bowls = [o for o in self.objects.values() if o.spec.container and o is not source and o.spec.kind == "bowl"]
        in_bowl = sum(self.particles.count_inside(b) for b in bowls)
        in_source = self.particles.count_inside(source)
        spilled = total - in_bowl - in_source
        return {"particles": total, "in_bowl": in_bowl, "in_source": in_source, "spilled": spilled,
                "pour_ratio": round(in_bowl / total, 4) if total else 0.0}

    def oracle(self, target: str | None = None, *, status: str | None = None,
               params: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Return the ground-truth judgement of the task so far (see :mod:`.oracles`).

        ``target`` names the object to judge; otherwise the run's ``params`` do (their ``object``),
        else what the tree picked.  ``status`` is the run's: a run that did not succeed placed nothing well.
        """
        return oracles.evaluate(self, self.monitor, target, status=status, params=params)

    def close(self) -> None:
        """Disconnect the physics client and give the freed heap back to the OS (:mod:`.heap`); idempotent."""
        if self.client >= 0:
            try:
                self.p.disconnect(physicsClientId=self.client)
            finally:
                self.client = -1
                heap.trim()

    def __enter__(self) -> SimWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
