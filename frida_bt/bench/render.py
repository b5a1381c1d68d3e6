"""Eye-in-hand camera speed: render, deprojection and the robot self-filter.

    frida-bt bench render --width 640 --height 480 --json -

Renders ``--n`` frames of a scene from ``table_stare`` (after one warm-up
frame) and reports the render time (``capture()``: TinyRenderer plus depth
linearisation) and the point-cloud time (``point_cloud()``) separately, in
wall milliseconds; ``cpu_p50_ms`` is the render's median CPU time of this
process, which a busy shared machine inflates much less than wall time.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bench's flags."""
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--n", type=int, default=30, help="frames to time")
    parser.add_argument("--scene", default="default")
    parser.add_argument("--seed", type=int, default=0)


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Time ``args.n`` renders and clouds; return percentiles in milliseconds."""
    from frida_bt.backends.sim.world import SimConfig, SimWorld

    with SimWorld(SimConfig(scene=args.scene, seed=args.seed, camera_width=args.width,
                            camera_height=args.height)) as world:
        world.camera.capture()
        render, cloud, cpu, points = [], [], [], 0
        for _ in range(args.n):
            t0, c0 = time.perf_counter(), time.process_time()
            frame = world.camera.capture()
            t1 = time.perf_counter()
            cpu.append((time.process_time() - c0) * 1e3)
            points = len(world.camera.point_cloud(frame))
            t2 = time.perf_counter()
            render.append((t1 - t0) * 1e3)
            cloud.append((t2 - t1) * 1e3)
            world.step(world.control_period)
    r, c = np.array(render), np.array(cloud)
    return {"bench": "render", "width": args.width, "height": args.height, "n": args.n, "scene": args.scene,
            "p50_ms": round(float(np.percentile(r, 50)), 2), "p95_ms": round(float(np.percentile(r, 95)), 2),
            "cpu_p50_ms": round(float(np.percentile(cpu, 50)), 2),
            "cloud_p50_ms": round(float(np.percentile(c, 50)), 2),
            "cloud_p95_ms": round(float(np.percentile(c, 95)), 2), "points": points}
