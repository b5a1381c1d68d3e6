"""rclpy plumbing the servers share: one context, a multi-threaded executor, a clean shutdown.

Only rclpy API that Humble has too (ActionServer, MultiThreadedExecutor,
``rclpy.init(context=...)``, ``try_shutdown``): on the robot these servers run
under FRIDA's own rclpy.
"""

from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Callable
from typing import Any

log = logging.getLogger("frida_bt.serve")

EXECUTOR_THREADS = 8
"""Executor threads: every action goal holds one while it runs, services need the rest."""


def configure_logging() -> None:
    """Servers log INFO and up to stderr, one line per event."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")


def check_environment() -> None:
    """Refuse to start rclpy where discovery could leave the machine, unless a domain was chosen.

    Uses the ros2 backend's isolation check (the same rule the client follows).
    """
    from frida_bt.backends.ros2 import isolation

    isolation.check_isolated()


class RosProcess:
    """A context, its nodes and a spinning executor; :meth:`run` blocks until SIGINT/SIGTERM."""

    def __init__(self, name: str) -> None:
        check_environment()  # before rclpy loads: a missing ROS or an open network is a usage error
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import MultiThreadedExecutor

        self.name = name
        self.context = Context()
        rclpy.init(context=self.context)
        self.executor = MultiThreadedExecutor(num_threads=EXECUTOR_THREADS, context=self.context)
        self.nodes: list[Any] = []
        self._stop = threading.Event()

    def node(self, name: str, **kwargs: Any) -> Any:
        """Create a node in this process's context and add it to the executor."""
        from rclpy.node import Node

        node = Node(name, context=self.context, **kwargs)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def run(self, on_stop: Callable[[], None] | None = None) -> None:
        """Spin until SIGINT/SIGTERM (or :meth:`stop`), then shut everything down in order."""
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: self._stop.set())
        spinner = threading.Thread(target=self._spin, name="executor", daemon=True)
        spinner.start()
        try:
            while not self._stop.wait(0.2):
                if not spinner.is_alive():
                    break
        finally:
            if on_stop is not None:
                on_stop()
            self.shutdown()
            spinner.join(timeout=5.0)

    def stop(self) -> None:
        """Make :meth:`run` return."""
        self._stop.set()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            while self.context.ok() and not self._stop.is_set():
                self.executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            pass
        except Exception as e:  # noqa: BLE001 - rclpy may raise RCLError once the context is gone
            if self.context.ok() and not self._stop.is_set():
                log.exception("executor stopped: %s", e)
        finally:
            self._stop.set()

    def shutdown(self) -> None:
        """Destroy the nodes and shut the context down; idempotent."""
        self.executor.shutdown(timeout_sec=2.0)
        for node in self.nodes:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001 - best effort at exit
                pass
        self.nodes.clear()
        self.context.try_shutdown()
