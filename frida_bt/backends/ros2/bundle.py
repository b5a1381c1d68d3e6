"""The ros2 backend bundle: the Protocols over FRIDA's nodes, on one rclpy node.

    bundle = make_ros2_backends()            # or: frida-bt run trees/pick.yaml object=bottle --backend ros2
    run("trees/pick.yaml", {"object": "bottle"}, backends=bundle)
    bundle.close()                           # the node

The same trees run unchanged: every call is a service call or an action goal
wrapped as a Job (calls.py), values cross the wire through convert.py.  The
clock is ROS time from ``/clock`` when a server publishes it (``use_sim_time``,
as with Gazebo or ``frida-bt serve sim``), else the wall clock.

Options (keyword arguments, or environment variables for the CLI):

* ``wait`` (``FRIDA_BT_ROS2_WAIT``): seconds a server may take to be discovered
  before its call fails with BACKEND_UNAVAILABLE (default calls.DISCOVERY_S);
* ``clock`` (``FRIDA_BT_ROS2_CLOCK``): ``auto`` (``/clock`` if published),
  ``ros`` (wait for ``/clock``) or ``wall``;
* ``extensions`` (``FRIDA_BT_ROS2_EXTENSIONS``, 1/0): use the frida_bt
  extension endpoints (motion options, guarded descent, stop, update_octomap);
  0 against FRIDA's own stack;
* ``deadlines``: a :class:`~frida_bt.backends.ros2.calls.Deadlines`, or a dict of
  its fields, to override the per-call deadlines.
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

from frida_bt.backends.bundle import Backends
from frida_bt.backends.ros2.calls import Caller, Deadlines
from frida_bt.backends.ros2.joints import JointStates
from frida_bt.backends.ros2.gripper import RosGripper
from frida_bt.backends.ros2.motion import RosMotion
from frida_bt.backends.ros2.node import RosClock, RosNode
from frida_bt.backends.ros2.perception import RosGrasping, RosPerception, RosPlacing
from frida_bt.constants import CLOCK_TOPIC, MOVE_JOINTS_ACTION_SERVER
from frida_bt.errors import UsageError

CLOCKS = ("auto", "ros", "wall")
SERVER_WITHOUT_CLOCK_S = 0.5
"""A motion server discovered this long without a /clock publisher is on the wall clock, seconds
(the server's endpoints are announced together, within milliseconds on loopback)."""
OPTIONS = ("wait", "clock", "extensions", "deadlines", "name")


def _env_options() -> dict[str, Any]:
    """The options the CLI passes through the environment."""
    out: dict[str, Any] = {}
    if os.environ.get("FRIDA_BT_ROS2_WAIT", "").strip():
        try:
            out["wait"] = float(os.environ["FRIDA_BT_ROS2_WAIT"])
        except ValueError as e:
            raise UsageError(f"FRIDA_BT_ROS2_WAIT must be seconds, got {os.environ['FRIDA_BT_ROS2_WAIT']!r}") from e
    if os.environ.get("FRIDA_BT_ROS2_CLOCK", "").strip():
        out["clock"] = os.environ["FRIDA_BT_ROS2_CLOCK"].strip()
    if os.environ.get("FRIDA_BT_ROS2_EXTENSIONS", "").strip():
        out["extensions"] = os.environ["FRIDA_BT_ROS2_EXTENSIONS"].strip() not in ("0", "false", "no")
    return out


def _deadlines(wait: float | None, deadlines: Deadlines | dict[str, float] | None) -> Deadlines:
    base = deadlines if isinstance(deadlines, Deadlines) else Deadlines()
    if isinstance(deadlines, dict):
        unknown = sorted(set(deadlines) - {f.name for f in dataclasses.fields(Deadlines)})
        if unknown:
            raise UsageError(f"backend 'ros2': unknown deadline(s) {', '.join(unknown)}; known: "
                             + ", ".join(f.name for f in dataclasses.fields(Deadlines)))
        base = dataclasses.replace(base, **{k: float(v) for k, v in deadlines.items()})
    if wait is not None:
        if wait <= 0:
            raise UsageError(f"backend 'ros2': wait must be positive seconds, got {wait}")
        base = dataclasses.replace(base, discovery=float(wait))
    return base


def _clock(node: RosNode, caller: Caller, mode: str) -> RosClock:
    """Return the tree's clock: ROS time when /clock is published (``auto``) or required (``ros``)."""
    if mode == "wall":
        return RosClock(node, use_sim_time=False)
    clock = RosClock(node, use_sim_time=True)
    if mode == "ros":
        if not clock.wait_first(caller.deadlines.discovery):
            raise UsageError(f"clock=ros: no {CLOCK_TOPIC} message within {caller.deadlines.discovery:g} s")
        return clock
    motion_server = node.action(_move_joints_type(), MOVE_JOINTS_ACTION_SERVER)
    # Look for a /clock publisher as long as a server may take to be discovered; stop early once
    # the motion server is there without one (a real robot, on the wall clock).
    deadline, ready_since = time.monotonic() + caller.deadlines.discovery, None
    while time.monotonic() < deadline:
        if node.publishers(CLOCK_TOPIC) > 0:
            return clock if clock.wait_first(caller.deadlines.discovery) else RosClock(node, use_sim_time=False)
        if motion_server.server_is_ready():
            ready_since = ready_since or time.monotonic()
            if time.monotonic() - ready_since > SERVER_WITHOUT_CLOCK_S:
                break
        time.sleep(0.02)
    return RosClock(node, use_sim_time=False)


def _move_joints_type() -> Any:
    from frida_interfaces.action import MoveJoints

    return MoveJoints


def make_ros2_backends(*, seed: int = 0, **options: Any) -> Backends:
    """Build the ros2 bundle on a fresh node.

    Args:
        seed: seeds the bundle's ``rng`` (the robot's answers are not seeded).
        **options: ``wait``, ``clock``, ``extensions``, ``deadlines``, ``name`` (the node name);
            unset ones come from the environment (module docstring).

    Returns:
        The bundle: perception, grasping, placing, motion, gripper, clock, and the node as
        ``ros2_node`` and in ``owned`` (``bundle.close()`` closes it).

    Raises:
        UsageError: an unknown or bad option, or a process not confined to loopback.
    """
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise UsageError(f"backend 'ros2': unknown option(s) {', '.join(unknown)}; known: {', '.join(OPTIONS)}")
    opts = {**_env_options(), **options}
    clock_mode = str(opts.get("clock", "auto"))
    if clock_mode not in CLOCKS:
        raise UsageError(f"backend 'ros2': clock must be one of {', '.join(CLOCKS)}, got '{clock_mode}'")
    deadlines = _deadlines(opts.get("wait"), opts.get("deadlines"))
    node = RosNode(str(opts.get("name", "frida_bt_client")))
    try:
        caller = Caller(node, deadlines)
        joints = JointStates(node)
        clock = _clock(node, caller, clock_mode)
    except BaseException:
        node.close()
        raise
    extensions = bool(opts.get("extensions", True))
    return Backends(
        perception=RosPerception(caller),
        grasping=RosGrasping(caller),
        placing=RosPlacing(caller),
        motion=RosMotion(caller, joints, extensions=extensions),
        gripper=RosGripper(caller, joints),
        clock=clock,
        owned=(node,),
        extra={"ros2_node": node},
    )


__all__ = ["CLOCKS", "OPTIONS", "make_ros2_backends"]
