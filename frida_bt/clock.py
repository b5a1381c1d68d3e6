"""Clocks the runtime owns and injects into behaviours (``setup(clock=...)``).

With the sim backend time is sim time, advanced by the runtime after each tick,
so timeouts are deterministic and runs go faster than real time.  On a robot
it is the wall clock.  py_trees' own Timeout reads time.monotonic(); frida's
timeout decorator reads this clock instead.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """Anything with a ``now()`` in seconds."""

    def now(self) -> float:
        """Return the current time, seconds."""
        ...


class SimClock:
    """Time that moves only when the runtime advances it."""

    def __init__(self, start: float = 0.0) -> None:
        self._now = start

    def now(self) -> float:
        """Return the current sim time, seconds."""
        return self._now

    def advance(self, dt: float) -> None:
        """Move time forward by ``dt`` seconds."""
        if dt < 0:
            raise ValueError("time cannot go backwards")
        self._now += dt


class WallClock:
    """Monotonic wall time from process start."""

    def __init__(self) -> None:
        self._t0 = time.monotonic()

    def now(self) -> float:
        """Return seconds since this clock was made."""
        return time.monotonic() - self._t0
