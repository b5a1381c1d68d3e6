"""One rclpy node per ros2 backend bundle: its own Context, spun in a daemon thread.

The tree ticks in the caller's thread and never spins: service futures and
goal handles are completed by an executor in a thread of its own, and Jobs
only look at them (``future.done()``).  The node lives in a private
``rclpy.Context`` so a host process that runs rclpy itself (FRIDA's task
manager, ``frida-bt serve manipulation``) keeps its own.

Humble's rclpy API only: ``rclpy.init(context=...)``, ``try_shutdown``, a
SingleThreadedExecutor (never the EventsExecutor: it hung and ignored
SIGTERM).  :meth:`RosNode.close` shuts the executor down and joins its
thread; a thread left spinning at interpreter exit aborts the process
("terminate called without an active exception"), so an ``atexit`` hook closes
any node its owner forgot.
"""

from __future__ import annotations

import atexit
import threading
import time
import weakref
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.action import ActionClient
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock as ClockMsg

from frida_bt.backends.ros2 import isolation

JOIN_TIMEOUT_S = 5.0
"""How long close() waits for the spin thread, seconds (it wakes within one executor wait)."""
SPIN_WAIT_S = 0.05
"""The longest one round of the spin thread waits, seconds.  rclpy's executor walks the node's
waitables without a lock, and a client made in the tick thread meanwhile was seen half made
(``'ActionClient' object has no attribute '_lock'`` killed the spin thread), so clients are
made between rounds: making one waits at most this long, once per endpoint."""

_OPEN: weakref.WeakSet[RosNode] = weakref.WeakSet()


class RosNode:
    """An rclpy node in a private context with a spinning executor thread, and its clients."""

    def __init__(self, name: str = "frida_bt_client", namespace: str = "/frida_bt") -> None:
        """Start a context, the node and its spin thread.

        Raises:
            UsageError: the process is not confined to loopback and has no deliberate domain.
        """
        isolation.check_isolated()
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._clients: dict[tuple[str, str], Any] = {}
        self._lock = threading.Lock()
        self._between_rounds = threading.RLock()  # re-entrant: a callback in a round may subscribe
        self._waiting = 0
        self._closed = False
        self._thread = threading.Thread(target=self._spin, name=f"rclpy-{name}", daemon=True)
        self._thread.start()
        _OPEN.add(self)

    def _spin(self) -> None:
        try:
            while not self._closed and self.context.ok():
                with self._between_rounds:
                    self.executor.spin_once(timeout_sec=SPIN_WAIT_S)
                if self._waiting:
                    time.sleep(0.001)  # let a thread that waits to make a client have the lock
        except (ExternalShutdownException, rclpy.executors.ShutdownException):
            pass
        except Exception:  # noqa: BLE001 - a context shut down under a waiting executor raises RCLError
            if not self._closed:
                raise

    # ------------------------------------------------------------------ endpoints
    def service(self, srv_type: Any, name: str) -> Any:
        """Return the (cached) client of service ``name``."""
        return self._client(("srv", name), lambda: self.node.create_client(srv_type, name))

    def action(self, action_type: Any, name: str) -> ActionClient:
        """Return the (cached) client of action ``name``."""
        return self._client(("action", name), lambda: ActionClient(self.node, action_type, name))

    def _client(self, key: tuple[str, str], make: Callable[[], Any]) -> Any:
        with self._lock:
            client = self._clients.get(key)
            if client is None:
                client = self._clients[key] = self._between(make)
            return client

    def _between(self, make: Callable[[], Any]) -> Any:
        """Make an entity of the node between two rounds of the spin thread (see SPIN_WAIT_S)."""
        self._waiting += 1
        try:
            with self._between_rounds:
                return make()
        finally:
            self._waiting -= 1

    def subscribe(self, msg_type: Any, topic: str, callback: Callable[[Any], None], *,
                  sensor: bool = False) -> Any:
        """Subscribe ``callback`` (called in the spin thread) to ``topic``."""
        qos = qos_profile_sensor_data if sensor else QoSProfile(depth=10)
        return self._between(lambda: self.node.create_subscription(msg_type, topic, callback, qos))

    def publishers(self, topic: str) -> int:
        """Return how many publishers of ``topic`` this node has discovered."""
        return self.node.count_publishers(topic)

    # ------------------------------------------------------------------ life
    @property
    def closed(self) -> bool:
        """Whether close() has run."""
        return self._closed

    def close(self) -> None:
        """Shut the executor down, join its thread, destroy the node and the context; idempotent."""
        if self._closed:
            return
        self._closed = True
        self.executor.shutdown(timeout_sec=JOIN_TIMEOUT_S)
        self._thread.join(JOIN_TIMEOUT_S)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        _OPEN.discard(self)


CLOCK_STALE_S = 2.0
"""After this long without a /clock message, seconds, sim time goes on at the wall clock's rate."""


class RosClock:
    """The tree's clock: ROS time from ``/clock`` once a message came, else the wall clock.

    A server on sim time (``frida-bt serve sim``, Gazebo, MuJoCo with use_sim_time)
    publishes ``/clock``; timeouts and budgets in the trees then run on the
    server's sim time, as ROS nodes with ``use_sim_time`` do.  Without a ``/clock``
    publisher the clock is monotonic wall time from when it was made.

    When ``/clock`` stops (the server died or hangs) for more than ``CLOCK_STALE_S``,
    time goes on from the last message at the wall clock's rate, so a tree waiting on
    the clock (a pour's hold, a timeout decorator) still ends; it never runs backwards.
    """

    def __init__(self, node: RosNode, use_sim_time: bool) -> None:
        self._t0 = time.monotonic()
        self._sim: float | None = None
        self._received = 0.0
        self._last = 0.0
        self.use_sim_time = use_sim_time
        if use_sim_time:
            node.subscribe(ClockMsg, "/clock", self._on_clock)

    def _on_clock(self, msg: ClockMsg) -> None:
        self._sim, self._received = msg.clock.sec + msg.clock.nanosec * 1e-9, time.monotonic()

    def wait_first(self, timeout: float) -> bool:
        """Wait up to ``timeout`` wall seconds for the first ``/clock`` message; return whether it came."""
        deadline = time.monotonic() + timeout
        while self._sim is None and time.monotonic() < deadline:
            time.sleep(0.01)
        return self._sim is not None

    def now(self) -> float:
        """Return ROS sim time when ``/clock`` is in use, else wall seconds since creation."""
        if not self.use_sim_time:
            return time.monotonic() - self._t0
        sim, received = self._sim, self._received
        if sim is None:
            return self._last
        silent = time.monotonic() - received
        self._last = max(self._last, sim + max(0.0, silent - CLOCK_STALE_S))
        return self._last


@atexit.register
def _close_all() -> None:
    for node in list(_OPEN):
        node.close()
