"""ROS 2 round trips on loopback against ``frida-bt serve sim``: goal-to-result and service calls.

``frida-bt bench ros2 --calls 50 --json -`` starts ``serve sim`` as a child
process (loopback discovery, a random domain, ended by its pid), then times,
from this process, ``--calls`` round trips of each of:

* ``move_joints_noop``: a MoveJoints goal to where the arm is (goal sent ->
  accepted -> result; the server answers without moving: the action's own cost);
* ``move_joints_small``: a MoveJoints goal that turns joint6 by 5 degrees and back
  (planning, execution on the sim clock, result);
* ``oracle``, ``get_collision_objects``: Trigger / scene services that do no
  physics (the service's own cost);
* ``detect``: DetectionHandler for the scene's target (a camera frame is rendered
  and searched on the server).

Each gets p50 and p95 in milliseconds.  The same child-process helper
(:class:`ServedSim`) serves ``frida-bt bench TREE --backend ros2``, which resets
the served world to each scene's seed before its run and reads the served
oracle after it (:func:`run_scenes`).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from frida_bt.bench._latency import histogram

READY_TEXT = "serve sim: ready"
START_TIMEOUT_S = 120.0
"""How long the served sim may take to build its world and announce itself, seconds."""
CALL_TIMEOUT_S = 120.0
"""One timed call's limit, seconds."""
STOP_GRACE_S = 5.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``frida-bt bench ros2``."""
    parser.add_argument("--calls", type=int, default=50, help="round trips timed per call kind")
    parser.add_argument("--scene", default="default", help="the served sim scene")
    parser.add_argument("--seed", type=int, default=0, help="the served sim seed")
    parser.add_argument("--timeout", type=float, default=1800.0, help="hard limit on the served sim's life, s")


class ServedSim:
    """``frida-bt serve sim`` as a child process on a loopback domain of its own, ended by its pid.

    Entering it also puts this process on the same domain (before rclpy loads).
    """

    def __init__(self, scene: str | None = "default", seed: int = 0, timeout: float = 1800.0) -> None:
        from frida_bt.backends.ros2 import isolation

        self._lease = isolation.lease_domain()
        self.domain = isolation.apply_loopback(domain=self._lease.domain)
        self._log = tempfile.NamedTemporaryFile(prefix="frida_bt_serve_sim_", suffix=".log", delete=False)
        argv = [sys.executable, "-m", "frida_bt.cli", "serve", "sim", "--scene", scene or "default", "--seed", str(seed)]
        env = isolation.loopback_env(dict(os.environ, PYTHONUNBUFFERED="1"), domain=self.domain)
        self.proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT, env=env,
                                     preexec_fn=_end_with_parent)
        self._watchdog = threading.Timer(timeout, self.stop)
        self._watchdog.daemon = True
        self._watchdog.start()

    def output(self) -> str:
        """What the server wrote so far."""
        return Path(self._log.name).read_text(errors="replace")

    def wait_ready(self, timeout: float = START_TIMEOUT_S) -> None:
        """Wait for the server's ready line (RuntimeError with its output if it dies or is slow)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if READY_TEXT in self.output():
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.1)
        raise RuntimeError(f"serve sim did not start:\n{self.output()[-3000:]}")

    def stop(self) -> None:
        """SIGTERM, then SIGKILL after a grace period; idempotent."""
        self._watchdog.cancel()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(STOP_GRACE_S)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._lease.release()

    def __enter__(self) -> ServedSim:
        self.wait_ready()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
        Path(self._log.name).unlink(missing_ok=True)


def _end_with_parent() -> None:
    """In the child, before exec: ask Linux for SIGTERM when the bench process dies, however it dies."""
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


class SimControl:
    """This process's client of the served sim's frida_bt extensions: reset to a seed, read the oracle."""

    def __init__(self) -> None:
        from rcl_interfaces.srv import SetParameters
        from std_srvs.srv import Trigger

        from frida_bt.backends.ros2.node import RosNode

        self.ros = RosNode("frida_bt_bench")
        self._types = (SetParameters, Trigger)

    def call(self, srv_type: Any, name: str, request: Any, timeout: float = CALL_TIMEOUT_S) -> Any:
        """Call a service and wait for its answer (RuntimeError when there is none)."""
        client = self.ros.service(srv_type, name)
        if not client.wait_for_service(timeout_sec=timeout):
            raise RuntimeError(f"no service {name}")
        return wait_future(client.call_async(request), timeout, name)

    def reset(self, scene: str | None, seed: int) -> None:
        """Rebuild the served world for ``scene`` and ``seed``."""
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue

        from frida_bt.constants import FRIDA_BT_RESET_SERVICE, SIM_NODE

        SetParameters, Trigger = self._types
        request = SetParameters.Request()
        request.parameters = [
            Parameter(name="scene", value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                         string_value=scene or "default")),
            Parameter(name="seed", value=ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=seed)),
        ]
        answer = self.call(SetParameters, f"{SIM_NODE}/set_parameters", request)
        if not all(r.successful for r in answer.results):
            raise RuntimeError(f"serve sim refused scene {scene} seed {seed}")
        done = self.call(Trigger, FRIDA_BT_RESET_SERVICE, Trigger.Request())
        if not done.success:
            raise RuntimeError(f"serve sim reset failed: {done.message}")

    def oracle(self) -> dict[str, Any]:
        """The served world's oracle."""
        from frida_bt.constants import FRIDA_BT_ORACLE_SERVICE

        answer = self.call(self._types[1], FRIDA_BT_ORACLE_SERVICE, self._types[1].Request())
        return dict(json.loads(answer.message)) if answer.success else {}

    def close(self) -> None:
        """Close the node."""
        self.ros.close()


def wait_future(future: Any, timeout: float, what: str) -> Any:
    """Block until an rclpy future (completed by a spinning executor) is done; return its result."""
    done = threading.Event()
    future.add_done_callback(lambda _f: done.set())
    if not done.wait(timeout):
        future.cancel()
        raise RuntimeError(f"{what}: no answer within {timeout:g} s")
    return future.result()


# --------------------------------------------------------------------------- bench ros2


def _timed(n: int, call: Callable[[], Any]) -> dict[str, Any]:
    """Time ``n`` calls: p50, p95 and min in ms, and their ``histogram`` (moved to the line's ``latency``)."""
    ms = []
    for _ in range(n):
        t0 = time.perf_counter()
        call()
        ms.append((time.perf_counter() - t0) * 1e3)
    q = statistics.quantiles(ms, n=100, method="inclusive") if len(ms) > 1 else [ms[0]] * 99
    return {"n": n, "p50_ms": round(q[49], 2), "p95_ms": round(q[94], 2), "min_ms": round(min(ms), 2),
            "histogram": histogram(ms)}


def _goal(control: SimControl, positions: list[float]) -> None:
    from frida_interfaces.action import MoveJoints

    from frida_bt.constants import JOINT_NAMES, MOVE_JOINTS_ACTION_SERVER

    client = control.ros.action(MoveJoints, MOVE_JOINTS_ACTION_SERVER)
    if not client.wait_for_server(timeout_sec=CALL_TIMEOUT_S):
        raise RuntimeError("no MoveJoints server")
    goal = MoveJoints.Goal(joint_positions=positions, joint_names=list(JOINT_NAMES))
    handle = wait_future(client.send_goal_async(goal), CALL_TIMEOUT_S, "MoveJoints goal")
    if not handle.accepted:
        raise RuntimeError("MoveJoints goal rejected")
    result = wait_future(handle.get_result_async(), CALL_TIMEOUT_S, "MoveJoints result").result
    if result.success <= 0:
        raise RuntimeError(f"MoveJoints failed with {result.success}")


def _joints(control: SimControl) -> list[float]:
    from sensor_msgs.msg import JointState

    from frida_bt.constants import JOINT_NAMES, JOINT_STATES_TOPIC

    got: list[list[float]] = []
    sub = control.ros.subscribe(JointState, JOINT_STATES_TOPIC,
                                lambda m: got.append([m.position[m.name.index(n)] for n in JOINT_NAMES]))
    deadline = time.monotonic() + CALL_TIMEOUT_S
    while not got and time.monotonic() < deadline:
        time.sleep(0.01)
    control.ros.node.destroy_subscription(sub)
    if not got:
        raise RuntimeError("no /joint_states")
    return got[-1]


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Start serve sim, time the round trips, stop it; return the JSON line."""
    from std_srvs.srv import Trigger

    with ServedSim(args.scene, args.seed, args.timeout) as server:
        from frida_interfaces.srv import DetectionHandler, GetCollisionObjects

        from frida_bt.constants import DETECTION_HANDLER_SERVICE, FRIDA_BT_ORACLE_SERVICE, GET_COLLISION_OBJECTS_SERVICE

        control = SimControl()
        try:
            target = control.oracle()["target"]
            q = _joints(control)
            turned = [*q[:5], q[5] + 0.0873]
            n = args.calls
            swing = iter(range(10**9))
            results = {
                "move_joints_noop": _timed(n, lambda: _goal(control, q)),
                "move_joints_small": _timed(n, lambda: _goal(control, turned if next(swing) % 2 == 0 else q)),
                "oracle": _timed(n, lambda: control.call(Trigger, FRIDA_BT_ORACLE_SERVICE, Trigger.Request())),
                "get_collision_objects": _timed(n, lambda: control.call(
                    GetCollisionObjects, GET_COLLISION_OBJECTS_SERVICE, GetCollisionObjects.Request())),
                "detect": _timed(n, lambda: control.call(
                    DetectionHandler, DETECTION_HANDLER_SERVICE, DetectionHandler.Request(label=target))),
            }
        finally:
            control.close()
        domain = server.domain
    latency = {kind: figures.pop("histogram") for kind, figures in results.items()}
    return {"bench": "ros2", "scene": args.scene, "seed": args.seed, "calls": args.calls, "domain": domain,
            "round_trips": results, "latency": latency}


# --------------------------------------------------------------------------- bench TREE --backend ros2


def run_scenes(tree: str, params: dict[str, Any], seeds: list[int], scene: str | None, max_sim_time: float,
               progress: Callable[[], None]) -> list[dict[str, Any]]:
    """Run ``tree`` once per seed through the ros2 backend against one served sim, reset to each seed.

    Returns the per-run dicts of :func:`frida_bt.bench.tree.one_run`, with the served oracle.
    """
    from frida_bt.backends import make_backends

    runs = []
    with ServedSim(scene, seeds[0] if seeds else 0):
        control = SimControl()
        backends = make_backends("ros2", seed=seeds[0] if seeds else 0)
        try:
            for seed in seeds:
                runs.append(_one_scene(tree, params, seed, scene, max_sim_time, control, backends))
                progress()
        finally:
            backends.close()
            control.close()
    return runs


def _one_scene(tree: str, params: dict[str, Any], seed: int, scene: str | None, max_sim_time: float,
               control: SimControl, backends: dict[str, Any]) -> dict[str, Any]:
    from frida_bt.bench.tree import LAYOUT_FAILED, layout_problem, run_summary
    from frida_bt.runtime import load_tree
    from frida_bt.runtime import run as run_tree
    from frida_bt.trace import Trace

    problem = layout_problem("sim", scene, seed)
    if problem is not None:
        return {"seed": seed, "status": LAYOUT_FAILED, "code": None, "layout_error": problem}
    control.reset(scene, seed)
    root = load_tree(tree, **params)
    trace = Trace(timings=False)
    result = run_tree(root, backends=backends, seed=seed, max_sim_time=max_sim_time, trace=trace)
    trace.close()
    return run_summary(seed, result, root, trace.records, control.oracle())
