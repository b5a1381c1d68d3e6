"""The embedded default backend: FRIDA simulated on one machine.

Composes the pybullet world (arm, gripper, camera, detector) with open3d
perception, the GPD-style grasp generator, heatmap placing and the
pinocchio + coal + OMPL + ruckig motion stack, and returns the keyword
arguments a tree's ``setup(**kwargs)`` takes.  This is the only place that
names all the concrete sim parts together.

    kwargs = make_sim_backends(seed=3, scene="default")
    run(root, backends=kwargs)         # or: frida-bt run trees/pick.yaml object=bottle

Two things tie the parts to the world's ground truth:

* the clock reads the world's sim time, so timeouts, the guarded descent and
  the run's ``sim_time_s`` all use the time physics has really advanced;
* the object a pick clusters (or flat-grasps) while nothing is held, and the
  object attached in the planning scene, become the world's target: its oracle
  judges the object the task commanded, whatever the scene's default, and does
  not count finger contacts on it as arm collisions.

The robot model (about 1 s to build) is cached per process, so bench workers
pay for it once.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np

from frida_bt.backends.base import Job
from frida_bt.backends.grasping.reach import WristGrasping, ik_reach
from frida_bt.backends.motion.planner import PlannedMotion
from frida_bt.backends.perception.camera_perception import CameraPerception
from frida_bt.backends.perception.heatmap import HeatmapPlacing
from frida_bt.backends.sim.furniture import mobile_base_object
from frida_bt.backends.sim.world import SimConfig, SimWorld
from frida_bt.clock import SimClock
from frida_bt.errors import UsageError
from frida_bt.types import Cluster, Point, Pose

_WORLD_OPTIONS = ("camera_width", "camera_height", "camera_noise", "detector_noise", "target")
"""``make_sim_backends`` options that go to :class:`SimConfig`."""
GRASP_BUDGET_S = 5.0
"""Wall-time cap of one grasp search, seconds: far above its ~0.3 s, so that a loaded
machine never cuts the search short and the same seed gives the same grasps."""
_SPAWN_KEYS = ("perception", "grasping", "motion", "reach", "wrist")
"""Each of these gets its own generator spawned from the bundle's seed, in this order."""


class WorldClock(SimClock):
    """The runtime's clock, reading sim time from the world that advances it."""

    def __init__(self, world: Any) -> None:
        super().__init__(float(world.now))
        self._world = world

    def now(self) -> float:
        """Return the world's sim time, seconds."""
        return float(self._world.now)

    def advance(self, dt: float) -> None:
        """Do nothing: sim time moves only by ``world.step`` (the runtime checks before advancing)."""


@functools.lru_cache(maxsize=1)
def robot_model() -> Any:
    """Return the xArm6 planning model of the sim's URDF, built once per process."""
    from frida_bt.backends.motion.robot_model import RobotModel

    return RobotModel.load()


class WorldMotion(PlannedMotion):
    """PlannedMotion whose attach/detach also tell the sim world (for its oracles)."""

    def __init__(self, world: SimWorld, **kwargs: Any) -> None:
        super().__init__(robot_model(), world.arm, frames=world.camera, now=lambda: float(world.now),
                         fixed=(mobile_base_object(),), **kwargs)
        self.world = world

    def attach(self, object_id: str, link: str = "gripper_grasp_frame") -> Job[None]:
        """Attach in the planning scene; the world then judges and ignores contacts with ``object_id``."""
        job = super().attach(object_id, link)
        if job.failure is None and object_id in self.world.objects:
            self.world.attach(object_id)
            self.world.target = object_id
        return job

    def detach(self, object_id: str) -> Job[None]:
        """Detach in the planning scene and in the world's bookkeeping."""
        job = super().detach(object_id)
        if job.failure is None:
            self.world.detach(object_id)
        return job

    def remove_objects(self, ids: Sequence[str] | None, include_attached: bool = False) -> Job[None]:
        """Remove from the planning scene; attached ones that go are no longer attached in the world either."""
        job = super().remove_objects(ids, include_attached)
        if job.failure is None and include_attached:
            for name in set(self.world.attached) if ids is None else set(ids) & self.world.attached:
                self.world.detach(name)
        return job


class WorldPerception(CameraPerception):
    """CameraPerception that tells the world which object the task is about, for its oracle.

    Clustering a label for a pick (or estimating a flat grasp of it) while the
    gripper carries nothing makes the nearest object with that label the
    oracle's target, so ``object=can`` in the default scene is judged on the can.
    """

    def __init__(self, world: SimWorld, **kwargs: Any) -> None:
        super().__init__(world.camera, world.detector, **kwargs)
        self.world = world

    def pick_cloud(self, label: str, point: Point) -> Job[Cluster]:
        """Cluster the object at ``point``; it becomes the oracle's target when nothing is held."""
        self._target(label, point.xyz)
        return super().pick_cloud(label, point)

    def flat_grasp(self, label: str, samples: int) -> Job[Pose]:
        """Estimate a flat grasp of ``label``; it becomes the oracle's target when nothing is held."""
        self._target(label, None)
        return super().flat_grasp(label, samples)

    def _target(self, label: str, near: tuple[float, float, float] | None) -> None:
        if self.world.attached:
            return
        named = [(n, o) for n, o in self.world.objects.items() if o.label == label]
        if not named:
            return
        if near is not None:
            named.sort(key=lambda item: float(np.linalg.norm(np.subtract(item[1].pose().position, near))))
        self.world.target = named[0][0]


def allow_sleeping(world: SimWorld) -> None:
    """Let resting objects (and particles) sleep: Bullet then skips them until something touches them.

    Objects at rest on the table are most of the physics cost (a cup is 16 convex
    parts); with sleeping, steps run about twice as fast in the default scene.  A
    contact with the moving gripper wakes the island it touches, so grasps, pushes
    and pours behave as before.
    """
    p = world.p
    bodies = [o.body_id for o in world.objects.values()]
    if world.particles is not None:
        bodies += list(world.particles.bodies)
    for body in bodies:
        p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=world.client)


def make_sim_backends(*, seed: int = 0, scene: str | None = None, gui: bool = False,
                      grasp_budget_s: float = GRASP_BUDGET_S, **options: Any) -> dict[str, Any]:
    """Build the sim world and every backend over it, seeded by ``seed``.

    Args:
        seed: seeds the scene layout, sensor noise and every backend's generator.
        scene: a packaged scene name or a scene YAML file; default ``default``.
        gui: open the pybullet window.
        grasp_budget_s: wall-time cap of one grasp search (:data:`GRASP_BUDGET_S`).
        **options: SimConfig fields (``camera_width``, ``camera_height``,
            ``camera_noise``, ``detector_noise``, ``target``).

    Returns:
        Setup kwargs: world, perception, grasping, placing, motion, gripper, clock, rng.

    Raises:
        UsageError: an unknown option or scene.
    """
    unknown = sorted(set(options) - set(_WORLD_OPTIONS))
    if unknown:
        raise UsageError(f"backend 'sim': unknown option(s) {', '.join(unknown)}; known: {', '.join(_WORLD_OPTIONS)}")
    world = SimWorld(SimConfig(scene=scene or "default", seed=seed, gui=gui, **options))
    allow_sleeping(world)
    rng = np.random.default_rng(seed)
    spawned = dict(zip(_SPAWN_KEYS, rng.spawn(len(_SPAWN_KEYS)), strict=True))
    motion = WorldMotion(world, rng=spawned["motion"])
    return {
        "world": world,
        "perception": WorldPerception(world, rng=spawned["perception"]),
        "grasping": WristGrasping(motion, spawned["wrist"], rng=spawned["grasping"], time_budget_s=grasp_budget_s,
                                  reach=ik_reach(motion, spawned["reach"])),
        "placing": HeatmapPlacing(),
        "motion": motion,
        "gripper": world.gripper,
        "clock": WorldClock(world),
        "rng": rng,
    }


__all__ = ["WorldClock", "WorldMotion", "WorldPerception", "WristGrasping", "allow_sleeping", "ik_reach", "make_sim_backends", "robot_model"]
