"""Deterministic, scripted fake backends: Perception, Grasping, Placing, Motion, Gripper.

For tests, ``frida-bt run --backend fake --inject SPEC``, docs and renders.
The fakes share one small world (boxes on a table at z = 0 along -y of
link_base, the commanded TCP, what the gripper holds), so postconditions
agree with actions: closing after a successful approach reports contact,
a held object moves with the gripper and is re-detected where it was placed,
attaching an id that is not in the scene or detaching one that is not
attached fails (as the motion backend does), a pose out of reach fails
IK_FAILED and one below the table COLLISION.

Script grammar (a string; ``;`` separates calls)::

    script   := entry (";" entry)*
    entry    := CALL "=" outcome ("," outcome)*
    outcome  := KIND [":" CODE] ["*" N] ["~" SECONDS]

``CALL`` is a Protocol method (detect, pick_cloud, place_cloud, flat_grasp,
rim_grasp, grasps, place_points, snap_to_plane, move_joints, move_to_pose,
guarded_descent, add_objects, remove_objects, attach, detach, clear_octomap,
update_octomap, open, close, state) or the leaf that makes it
(close_gripper, open_gripper, generate_grasps, cluster_object, ...).
Outcomes apply in call order; the last one repeats; unscripted calls are ok.
Instead of a call, an entry may name a node: a leaf name (``lift``,
``object_in_gripper``), a node's name (``pre_grasp``) or the last segments of
its path (``take/lift``, ``first_look/table_stare``); it applies to every call
that node makes, before any entry for the call (the most specific entry wins),
so ``approach``, ``move_to_grasp`` and ``lift``, which all call move_to_pose,
can be faulted one at a time.  A run refuses a node entry that names no node of
its tree.

``KIND``:
  * ``ok`` - the world's answer (which may still be a failure: detecting an
    absent label gives OBJECT_NOT_FOUND, a pose out of reach IK_FAILED);
  * ``miss`` - the call's "nothing" failure: OBJECT_NOT_FOUND (detect,
    flat/rim grasp), NO_CLUSTER, NO_PLANE, NO_GRASP, NO_PLACE_POINT,
    IK_FAILED (move_to_pose), PLAN_FAILED (move_joints), NO_CONTACT (descent);
  * ``fail:CODE`` - fail with that code (kind from the code: PLAN_FAILED is
    PLANNING, GRASP_SLIPPED is EXECUTION, ...);
  * ``slip`` - close: the fingers shut on nothing (no contact); state: a held
    object slips out (contact lost);
  * ``far`` - detect: a detection 1.5 m away (beyond PICK_MAX_DISTANCE);
  * ``raise`` - the call itself raises a BackendError (BACKEND_ERROR: a driver's fault reported
    as an exception); a bug in our own code is not scripted: it raises and ends the run;
  * ``hang`` - the Job never finishes (for timeouts and preemption).

``*N`` repeats an outcome N times; ``~S`` is its latency in sim seconds: the
Job stays RUNNING until the clock has advanced S (default 0: it finishes on
its first poll).  Example: ``detect=miss*2,ok;close_gripper=ok~0.5;move_to_pose=fail:PLAN_FAILED``.

A dict script takes ``calls`` ({CALL: "outcomes" or [outcomes]}),
``latency`` ({CALL: seconds}, defaults per call) and ``objects``
({label: {xy: [x, y], size: [sx, sy, sz]}}, replacing the default scene).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from frida_bt.backends.bundle import Backends
from frida_bt.backends.fake.robot import FakeGripper, FakeMotion
from frida_bt.backends.fake.script import Script, parse
from frida_bt.backends.fake.sensing import FakeGrasping, FakePerception, FakePlacing
from frida_bt.backends.fake.world import DEFAULT_OBJECTS, FakeObject, FakeWorld, objects_from
from frida_bt.clock import SimClock
from frida_bt.errors import UsageError

__all__ = ["DEFAULT_OBJECTS", "FakeObject", "FakeWorld", "make_fake_backends"]


def make_fake_backends(script: str | Mapping[str, Any] | None = None, seed: int = 0) -> Backends:
    """Return the bundle of a fake run: perception, grasping, placing, motion, gripper, clock, script.

    Args:
        script: outcomes per call (see the module docstring), a dict, or None for all-ok.
        seed: seeds the millimetre noise on cluster points; same seed, same values.

    Returns:
        The :class:`Backends` (``BehaviourTree.setup(**bundle)``); the runtime advances
        ``clock`` (a SimClock) and checks ``script``'s node entries against the tree.
        Every fake has ``.world``, the shared FakeWorld.
    """
    calls, options = parse(script)
    unknown = set(options) - {"latency", "objects"}
    if unknown:
        raise UsageError(f"fake script: unknown option(s) {', '.join(sorted(unknown))}; known: calls, latency, objects")
    clock = SimClock()
    world = FakeWorld(Script(calls, options.get("latency")), clock, objects_from(options.get("objects")))
    rng = np.random.default_rng(seed)
    return Backends(
        perception=FakePerception(world, rng),
        grasping=FakeGrasping(world),
        placing=FakePlacing(world),
        motion=FakeMotion(world),
        gripper=FakeGripper(world),
        clock=clock,
        script=world.script,
    )
