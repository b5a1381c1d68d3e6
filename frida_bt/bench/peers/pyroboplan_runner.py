"""Run pyroboplan 1.3.1 on the plan bench's queries; executed by the peer venv's python.

    <peer-venv>/bin/python pyroboplan_runner.py < problem.json > results.json

Standalone on purpose: the peer venv has pyroboplan and its pinned pin 4.0.0,
not frida_bt.  The problem gives the URDF, the gripper joints to lock, the
obstacle boxes, the collision pairs (by geometry name, the same as ours) and
the queries.  Per query: RRT-Connect (bidirectional, unbounded extend step --
pyroboplan's fastest setting -- goal bias 0.15, collision checks every
``resolution`` rad), then its own ``shortcut_path`` (100 iterations, same
resolution), then a re-check of the shortcut output at the same resolution:
pyroboplan 1.3.1 splices in segments it never checked, and an output that
fails the re-check counts as a failure.
"""

from __future__ import annotations

import json
import sys
import time

import coal
import numpy as np
import pinocchio as pin
from pyroboplan.planning.path_shortcutting import shortcut_path
from pyroboplan.planning.rrt import RRTPlanner, RRTPlannerOptions
from pyroboplan.planning.utils import check_collisions_along_path, discretize_joint_space_path

CHECKS = [0]


def _counting(fn):
    def wrapper(*args, **kwargs):
        CHECKS[0] += 1
        return fn(*args, **kwargs)

    return wrapper


def build(problem: dict) -> tuple[pin.Model, pin.GeometryModel]:
    """The reduced 6-DOF model, convex hulls, obstacles and the given pairs."""
    full, collision, _ = pin.buildModelsFromUrdf(problem["urdf"], package_dirs=problem["package_dirs"])
    q_ref = pin.neutral(full)
    locked = []
    for name in problem["locked_joints"]:
        jid = full.getJointId(name)
        q_ref[full.joints[jid].idx_q] = problem["gripper_opening"]
        locked.append(jid)
    model, geom = pin.buildReducedModel(full, collision, locked, q_ref)
    for g in geom.geometryObjects:
        g.geometry.buildConvexHull(True, "Qt")
        g.geometry = g.geometry.convex
        g.geometry.computeLocalAABB()
    for box in problem["boxes"]:
        geom.addGeometryObject(pin.GeometryObject(box["name"], 0, 0, pin.SE3(np.array(box["pose"])),
                                                  coal.Box(*box["size"])))
    index = {g.name: i for i, g in enumerate(geom.geometryObjects)}
    for a, b in problem["pairs"]:
        geom.addCollisionPair(pin.CollisionPair(index[a], index[b]))
    lo, hi = np.array(problem["lower"]), np.array(problem["upper"])
    model.lowerPositionLimit, model.upperPositionLimit = lo, hi
    return model, geom


def main() -> None:
    """Read the problem from stdin, write one result per query to stdout."""
    problem = json.load(sys.stdin)
    out_stream = sys.stdout
    sys.stdout = sys.stderr  # pyroboplan prints its failures; keep stdout for the JSON
    model, geom = build(problem)
    pin.computeCollisions = _counting(pin.computeCollisions)  # count states checked
    res = problem["resolution"]
    out = []
    for i, (q0, q1) in enumerate(problem["queries"]):
        options = RRTPlannerOptions(max_step_size=res, max_connection_dist=np.inf, rrt_connect=True,
                                    bidirectional_rrt=True, goal_biasing_probability=0.15,
                                    max_planning_time=problem["max_planning_time"],
                                    rng_seed=problem["seed"] + i)
        planner = RRTPlanner(model, geom, options)
        CHECKS[0] = 0
        t0, p0 = time.perf_counter(), time.process_time()
        path = planner.plan(np.array(q0), np.array(q1))
        t_plan = time.perf_counter() - t0
        if not path:
            out.append({"success": False, "plan_ms": t_plan * 1e3})
            continue
        short = shortcut_path(model, geom, [np.array(q) for q in path], max_iters=problem["shortcut_iters"],
                              max_step_size=res)
        t_total, cpu = time.perf_counter() - t0, time.process_time() - p0
        checks = CHECKS[0]
        dense = discretize_joint_space_path(short, res)
        valid = not check_collisions_along_path(model, geom, dense)
        out.append({"success": True, "valid": bool(valid), "plan_ms": t_plan * 1e3, "total_ms": t_total * 1e3, "cpu_ms": cpu * 1e3,
                    "checks": checks, "seconds": t_total, "path": [list(map(float, q)) for q in short]})
    json.dump(out, out_stream)


if __name__ == "__main__":
    main()
