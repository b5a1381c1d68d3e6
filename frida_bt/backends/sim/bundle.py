"""The embedded default backend: FRIDA simulated on one machine.

Composes the pybullet world (arm, gripper, camera, detector) with open3d
perception, the GPD-style grasp generator, heatmap placing and the
pinocchio + coal + OMPL + ruckig motion stack, and returns them as one
:class:`~frida_bt.backends.bundle.Backends` bundle.  This is the only place that
names all the concrete sim parts together.

    bundle = make_sim_backends(seed=3, scene="default")
    run(root, backends=bundle)         # or: frida-bt run trees/pick.yaml object=bottle

Two things tie the parts to the world's ground truth:

* the clock reads the world's sim time, so timeouts, the guarded descent and
  the run's ``sim_time_s`` all use the time physics has really advanced;
* perception and motion tell an :class:`~frida_bt.backends.sim.target.OracleTarget`
  what the task is about (``TaskEvents``): the object a pick clusters (or
  flat-grasps) while nothing is held, and the object attached in the planning
  scene, become the world's target, so its oracle judges the object the task
  commanded, whatever the scene's default, and does not count finger contacts on
  it as arm collisions.  The backends themselves are the plain stacks.

The robot model (about 1 s to build) is cached per process, so bench workers
pay for it once.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from frida_bt.backends.base import TaskEvents
from frida_bt.backends.bundle import BackendOptions, Backends
from frida_bt.backends.grasping.reach import WristGrasping, ik_reach
from frida_bt.backends.motion.planner import PlannedMotion
from frida_bt.backends.perception.camera_perception import CameraPerception
from frida_bt.backends.perception.heatmap import HeatmapPlacing
from frida_bt.backends.sim import heap
from frida_bt.backends.sim.furniture import mobile_base_object
from frida_bt.backends.sim.target import OracleTarget
from frida_bt.backends.sim.world import SimConfig, SimWorld
from frida_bt.clock import SimClock
from frida_bt.errors import UsageError
from frida_bt.recording import NullRecorder

_WORLD_OPTIONS = ("camera_width", "camera_height", "camera_noise", "detector_noise", "target")
"""``make_sim_backends`` options that go to :class:`SimConfig`."""
_BUNDLE_OPTIONS = ("grasp_budget_s",)
"""``make_sim_backends`` options of the backends themselves: the grasp search's wall-time cap."""
GRASP_BUDGET_S = float("inf")
"""Wall-time cap of one grasp search, seconds: none on the sim, whose search is bounded by its
config's sample rounds.  Any finite cap lets a loaded machine cut a search short, and then the
same seed gives other grasps (a 5 s cap did, at load 10 on 2 cores); a robot may set one."""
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


def world_motion(world: SimWorld, rng: np.random.Generator, events: TaskEvents | None = None) -> PlannedMotion:
    """Return the motion stack on the sim's arm and camera, with the mobile base as a fixed obstacle."""
    return PlannedMotion(robot_model(), world.arm, frames=world.camera, now=lambda: float(world.now),
                         fixed=(mobile_base_object(),), rng=rng, events=events)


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


def make_sim_backends(options: BackendOptions | None = None, /, **fields: Any) -> Backends:
    """Build the sim world and every backend over it, seeded by ``options.seed``.

    Args:
        options: seed (the scene layout, sensor noise and every backend's generator), scene (a
            packaged scene name or a scene YAML file; default ``default``), gui (the pybullet
            window), recorder, and in ``extra`` SimConfig fields (``camera_width``, ``camera_height``,
            ``camera_noise``, ``detector_noise``, ``target``) and ``grasp_budget_s`` (the grasp
            search's wall-time cap, :data:`GRASP_BUDGET_S`).
        **fields: :class:`BackendOptions` fields (or SimConfig fields) by name, over ``options``.

    Returns:
        The bundle: world, perception, grasping, placing, motion, gripper, clock, rng, recorder.

    Raises:
        UsageError: an unknown option or scene.
    """
    opts = BackendOptions.of(options, **fields)
    known = _WORLD_OPTIONS + _BUNDLE_OPTIONS
    unknown = sorted(set(opts.extra) - set(known))
    if unknown:
        raise UsageError(f"backend 'sim': unknown option(s) {', '.join(unknown)}; known: {', '.join(known)}")
    world_options = {k: v for k, v in opts.extra.items() if k in _WORLD_OPTIONS}
    grasp_budget_s = float(opts.extra.get("grasp_budget_s", GRASP_BUDGET_S))
    if opts.inject:
        raise UsageError("backend 'sim': inject through make_backends('sim', inject=...), which wraps the bundle")
    world = SimWorld(SimConfig(scene=opts.scene or "default", seed=opts.seed, gui=opts.gui, **world_options))
    allow_sleeping(world)
    rng = np.random.default_rng(opts.seed)
    spawned = dict(zip(_SPAWN_KEYS, rng.spawn(len(_SPAWN_KEYS)), strict=True))
    target = OracleTarget(world)
    motion = world_motion(world, spawned["motion"], target)
    heap.freeze_long_lived()  # after the first bundle's imports, before any tick: no long GC pause in a run
    return Backends(
        world=world,
        perception=CameraPerception(world.camera, world.detector, rng=spawned["perception"], events=target),
        grasping=WristGrasping(motion, spawned["wrist"], rng=spawned["grasping"], time_budget_s=grasp_budget_s,
                               reach=ik_reach(motion, spawned["reach"])),
        placing=HeatmapPlacing(),
        motion=motion,
        gripper=world.gripper,
        clock=WorldClock(world),
        rng=rng,
        recorder=opts.recorder or NullRecorder(),
    )


__all__ = ["WorldClock", "WristGrasping", "allow_sleeping", "ik_reach", "make_sim_backends", "robot_model",
           "world_motion"]
