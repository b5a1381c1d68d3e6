"""A child process that runs named functions for the compute worker, so that they do not hold this process's GIL.

Some compute keeps the GIL for long stretches: pybullet's camera render for its
whole call (about 50 ms a frame), open3d's normal estimation, numpy's sorts of
structured rows, and the grasp search's many numpy calls one after the other
(each hands the GIL back, but a host's tick thread then waits a switch interval,
5 ms, for every one of its own GIL acquisitions).  Run in the compute worker,
they stopped a host's tick thread for as long.  A child process holds its own
GIL, so the worker only waits on a pipe, and the host ticks on.

    value = CHILD.call(gpd.SEARCH_TARGET, cluster, cfg, ...)   # "frida_bt.backends.grasping.gpd:search_in_child"

The function is named, not pickled, and runs in a fresh interpreter (imports once,
on its first call); its arguments and value are pickled.  A module that keeps state
in the child (the render replica of ``sim.render_process``) keeps it in a global of
its own.  The child is started on the first call and ends with its parent (or on
:meth:`ChildProcess.close`).
"""

from __future__ import annotations

import importlib
import os
import socket
import subprocess
import sys
import threading
from collections import Counter
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

START_TIMEOUT_S = 120.0
"""How long a call may take, the child's start included (imports and URDF loading on a busy machine)."""


class ChildProcess:
    """A fresh interpreter that runs ``module:function`` targets; started on first use, one call at a time."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._conn: Any = None
        self._process: Any = None
        self.calls: Counter[str] = Counter()
        """Calls answered so far, by target."""

    def call(self, target: str, *args: Any) -> Any:
        """Run ``target`` (``"package.module:function"``) on ``args`` in the child; return its value.

        Raises:
            RuntimeError: the child failed (the message names its exception) or did not answer in time.
        """
        with self._lock:
            conn = self._started()
            conn.send((target, args))
            if not conn.poll(START_TIMEOUT_S):
                raise RuntimeError(f"the child process did not answer {target!r} in {START_TIMEOUT_S:g} s")
            try:
                ok, value = conn.recv()
            except EOFError:
                raise RuntimeError(f"the child process ended on {target!r} (its error is on stderr)") from None
            if not ok:
                raise RuntimeError(f"the child process failed on {target!r}: {value}")
            self.calls[target] += 1
            return value

    def close(self) -> None:
        """End the child (idempotent); the next call starts another."""
        with self._lock:
            if self._process is None:
                return
            try:
                self._conn.send(None)
            except OSError:
                pass  # already gone
            try:
                self._process.wait(10.0)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
            self._conn.close()
            self._conn = self._process = None

    def _started(self) -> Connection:
        if self._process is not None and self._process.poll() is None:
            return self._conn
        # A fresh interpreter, not multiprocessing's fork (the parent has threads and a pybullet
        # client) nor its spawn (which re-runs the host's main script unless it is guarded).
        ours, theirs = socket.socketpair()
        root = str(Path(__file__).resolve().parents[2])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))}
        self._process = subprocess.Popen(
            [sys.executable, "-m", __name__, str(theirs.fileno())], pass_fds=[theirs.fileno()],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, env=env)
        theirs.close()
        self._conn = Connection(ours.detach())
        return self._conn


def _serve(conn: Connection) -> None:
    """The child: run each target asked for until told to close (or the parent goes away)."""
    while True:
        try:
            message = conn.recv()
        except EOFError:
            return
        if message is None:
            return
        target, args = message
        try:
            module, name = target.split(":")
            conn.send((True, getattr(importlib.import_module(module), name)(*args)))
        except Exception as e:  # noqa: BLE001 - reported to the parent, which raises it there
            conn.send((False, f"{type(e).__name__}: {e}"))


CHILD = ChildProcess()
"""The process's compute child (renders and grasp searches asked for in the compute worker)."""


if __name__ == "__main__":
    _serve(Connection(int(sys.argv[1])))
