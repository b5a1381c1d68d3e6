"""A thread that owns a set of backends: it builds them, then serves requests, and nobody else touches them.

The sim world (pybullet) and the planners are not thread-safe, so each server
keeps its backends on one thread of its own; :meth:`start` waits until that
thread has built them and re-raises what building raised.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from frida_bt.backends.bundle import Backends


class BackendThread:
    """Builds ``build()``'s backends on its own thread, then runs :meth:`_serve` there."""

    def __init__(self, name: str, build: Callable[[], Backends]) -> None:
        self._build = build
        self.backends = Backends()  # empty until built: closing it closes nothing
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._main, name=name, daemon=True)

    def start(self, timeout: float = 120.0) -> None:
        """Start the thread and wait until the backends are built (raises what building raised)."""
        self._thread.start()
        if not self._ready.wait(timeout):
            raise TimeoutError(f"{self._thread.name}: backends not built within {timeout:g} s")
        if self._error is not None:
            raise self._error

    def _main(self) -> None:
        try:
            self.backends = self._build()
            self._built()
        except BaseException as e:  # noqa: BLE001 - reported to start()
            self._error = e
            self._ready.set()
            return
        self._ready.set()
        self._serve()

    def _built(self) -> None:
        """On the thread, right after building (before start() returns)."""

    def _serve(self) -> None:
        raise NotImplementedError
