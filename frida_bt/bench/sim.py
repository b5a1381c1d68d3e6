"""Physics speed: sim seconds per wall second with the arm moving, no rendering.

    frida-bt bench sim --json -

The arm sweeps between ``table_stare`` and ``front_stare`` (tracked at the
physics rate) while the gripper opens and closes, stepping one control period
per tick as the runtime does, for ``--seconds`` of sim time.  The oracle's
contact monitor is on.  ``--scene pour`` adds the 20 pour particles.

``realtime_factor`` is sim seconds per wall second.  On a shared machine it
mostly measures the other processes, so the line also has
``cpu_realtime_factor`` (sim seconds per second of this process's CPU time)
and ``tick_realtime_factor_p50`` (one control period over the median tick).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from frida_bt.backends.base import JobStatus
from frida_bt.constants import NAMED_POSES
from frida_bt.types import Trajectory


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bench's flags."""
    parser.add_argument("--seconds", type=float, default=30.0, help="sim seconds to run")
    parser.add_argument("--scene", default="default")
    parser.add_argument("--seed", type=int, default=0)


def sweep(start: np.ndarray, goal: np.ndarray, duration: float) -> Trajectory:
    """Return a smooth (cosine-eased) joint trajectory from ``start`` to ``goal`` sampled at 240 Hz."""
    t = np.linspace(0.0, duration, int(duration * 240) + 1)
    s = 0.5 - 0.5 * np.cos(np.pi * t / duration)
    ds = 0.5 * np.pi / duration * np.sin(np.pi * t / duration)
    return Trajectory(t, start + np.outer(s, goal - start), np.outer(ds, goal - start))


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the sweep for ``args.seconds``; return the realtime factor and per-tick step times."""
    from frida_bt.backends.sim.world import SimConfig, SimWorld

    with SimWorld(SimConfig(scene=args.scene, seed=args.seed, camera_width=32, camera_height=24)) as world:
        poses = [np.array(NAMED_POSES["table_stare"]), np.array(NAMED_POSES["front_stare"])]
        job, gripper, leg = None, world.gripper.close(), 0
        ticks: list[float] = []
        wall0, cpu0 = time.perf_counter(), time.process_time()
        while world.now < args.seconds:
            if job is None or job.poll() is not JobStatus.RUNNING:
                leg += 1
                job = world.arm.execute(sweep(np.array(world.arm.joints()), poses[leg % 2], 2.0))
            if gripper.poll() is not JobStatus.RUNNING:
                gripper = world.gripper.open() if leg % 2 else world.gripper.close()
            t0 = time.perf_counter()
            world.step(world.control_period)
            ticks.append((time.perf_counter() - t0) * 1e3)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        sim_s = world.now
    ms = np.array(ticks)
    return {"bench": "sim", "scene": args.scene, "sim_s": round(sim_s, 3), "wall_s": round(wall, 3),
            "realtime_factor": round(sim_s / wall, 2), "steps_per_s": round(sim_s * 240 / wall, 1),
            "cpu_realtime_factor": round(sim_s / cpu, 2),
            "tick_realtime_factor_p50": round(world.control_period * 1e3 / float(np.percentile(ms, 50)), 2),
            "tick_p50_ms": round(float(np.percentile(ms, 50)), 3), "tick_p95_ms": round(float(np.percentile(ms, 95)), 3),
            "legs": leg}
