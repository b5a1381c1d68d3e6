"""Fixtures for the ROS 2 tests: loopback isolation, a clear skip without ROS, child processes.

pytest imports this file before any test module under tests/ros2, so the environment set here - the
loopback discovery range and a domain id leased for this session (one per xdist worker, never shared
with another live session on the machine) - is in place before any test imports rclpy, and every
child process inherits it.

* Mark a test (or a module, with ``pytestmark``) ``@pytest.mark.ros`` when it needs rclpy and the built
  frida_interfaces: it is skipped with the reason where they are absent. `make test` installs them, so
  in CI they run. A module that imports rclpy at its top must ``pytest.importorskip`` it first.
* ``ros_processes`` starts ``frida-bt ...`` or a Python script as a separate process with that
  environment, its output in a file, ended by its own pid (SIGTERM, then SIGKILL after a grace period)
  when the test ends or its hard timeout fires, whichever comes first; after a SIGKILL the Fast DDS
  shared-memory segments it left are cleaned.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import pytest

from frida_bt.backends import BackendUnavailable

try:
    from frida_bt.backends.ros2 import isolation
except BackendUnavailable as missing:
    isolation = None
    ROS_MISSING = f"{missing}; `make test` installs it"
else:
    ROS_MISSING = ""

BIN = Path(sys.executable).parent
GRACE_S = 5.0
"""How long a child gets between SIGTERM and SIGKILL: an executor shutting down takes about a second."""
DEFAULT_TIMEOUT_S = 120.0
"""A child's hard timeout when the test gives none."""

if isolation is not None:
    _LEASE = isolation.lease_domain()  # held until this process exits
    isolation.apply_loopback(domain=_LEASE.domain)


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "ros: needs rclpy and the built frida_interfaces (skipped without them)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if not ROS_MISSING:
        return
    skip = pytest.mark.skip(reason=ROS_MISSING)
    for item in items:
        if item.get_closest_marker("ros") is not None:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def ros_domain() -> int:
    """This session's ROS_DOMAIN_ID (skips the test where ROS is absent)."""
    if isolation is None:
        pytest.skip(ROS_MISSING)
    return _LEASE.domain


class RosChild:
    """A child process under a hard timeout, its stdout and stderr in ``log``."""

    def __init__(self, name: str, argv: Sequence[str], log: Path, env: dict[str, str], timeout: float,
                 cwd: Path | None) -> None:
        self.name = name
        self.argv = list(argv)
        self.log = log
        self.killed = False
        self.timed_out = False
        self._lock = threading.Lock()
        with log.open("wb") as out:
            self.proc = subprocess.Popen(self.argv, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                         env=env, cwd=cwd)
        self._watchdog = threading.Timer(timeout, self._on_timeout)
        self._watchdog.daemon = True
        self._watchdog.start()

    @property
    def pid(self) -> int:
        return self.proc.pid

    def output(self) -> str:
        """Everything the child wrote so far."""
        return self.log.read_text(errors="replace")

    def wait_for_output(self, text: str, timeout: float) -> bool:
        """Return True once ``text`` appears in the output; False when the child ends or ``timeout`` passes."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if text in self.output():
                return True
            if self.proc.poll() is not None:
                return text in self.output()
            time.sleep(0.05)
        return False

    def wait(self, timeout: float) -> int:
        """Wait for the child to exit by itself and return its exit code (raises on timeout)."""
        return self.proc.wait(timeout)

    def stop(self, grace: float = GRACE_S) -> int:
        """End the child by its pid: SIGTERM, then SIGKILL after ``grace`` seconds; return its exit code."""
        with self._lock:
            self._watchdog.cancel()
            self.killed = isolation.end_process(self.proc, grace) or self.killed
            return self.proc.returncode

    def kill(self) -> None:
        """SIGKILL the child now, by its pid (a crash, for tests of a server dying mid-goal).

        Its Fast DDS shared-memory segments are cleaned when the test ends.
        """
        with self._lock:
            self._watchdog.cancel()
            if self.proc.poll() is None:
                self.proc.kill()
                self.killed = True
            self.proc.wait()

    def _on_timeout(self) -> None:
        self.timed_out = True
        self.stop()

    def describe(self) -> str:
        """A few lines for an assertion message: the command, how it ended and the end of its output."""
        how = "timed out" if self.timed_out else f"exit {self.proc.returncode}"
        tail = "\n".join(self.output().splitlines()[-30:])
        return f"{self.name} ({' '.join(self.argv)}): {how}{', SIGKILLed' if self.killed else ''}\n{tail}"


def clean_fastdds_shm() -> None:
    """Remove the shared-memory segments and ports that dead Fast DDS participants left in /dev/shm.

    ``fastdds shm clean`` deletes only the segments whose owner's lock is gone, so live processes of
    other sessions keep theirs. Its launcher runs ``python3`` from PATH: put this venv's first.
    """
    fastdds = shutil.which("fastdds", path=str(BIN))
    if fastdds is None:
        return
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    subprocess.run([fastdds, "shm", "clean"], env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=60, check=False)


class RosProcesses:
    """Starts children for one test and ends them all when it ends."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.children: list[RosChild] = []

    def spawn(self, argv: Sequence[str], *, name: str | None = None, timeout: float = DEFAULT_TIMEOUT_S,
              env: dict[str, str] | None = None, cwd: Path | None = None) -> RosChild:
        """Start ``argv`` with the session's loopback environment plus ``env``, under a hard ``timeout``."""
        assert isolation is not None, "ros_processes skips where ROS is absent"
        name = name or f"{Path(argv[0]).name}-{len(self.children)}"
        child_env = isolation.loopback_env(dict(os.environ, PYTHONUNBUFFERED="1", **(env or {})))
        child = RosChild(name, argv, self.folder / f"{name}.log", child_env, timeout, cwd)
        self.children.append(child)
        return child

    def frida_bt(self, *args: str, **kwargs: object) -> RosChild:
        """Start ``frida-bt ARGS...`` from this venv."""
        return self.spawn([str(BIN / "frida-bt"), *args], **kwargs)  # type: ignore[arg-type]

    def python(self, script: str | Path, *args: str, **kwargs: object) -> RosChild:
        """Start this venv's Python on a script file, or on source text written to a file first."""
        if isinstance(script, str):
            path = self.folder / f"script-{len(self.children)}.py"
            path.write_text(script)
            script = path
        return self.spawn([sys.executable, str(script), *args], **kwargs)  # type: ignore[arg-type]

    def stop_all(self) -> None:
        """End every child still running, newest first; clean shm after any SIGKILL."""
        for child in reversed(self.children):
            child.stop()
        if any(child.killed for child in self.children):
            clean_fastdds_shm()


@pytest.fixture
def ros_processes(ros_domain: int, tmp_path: Path) -> Iterator[RosProcesses]:
    """Start ROS processes for this test (see :class:`RosProcesses`); all are ended when it ends."""
    folder = tmp_path / "processes"
    folder.mkdir()
    procs = RosProcesses(folder)
    try:
        yield procs
    finally:
        procs.stop_all()
