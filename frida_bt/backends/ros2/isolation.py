"""Keep ROS 2 traffic on this machine: the loopback environment every frida_bt ROS process runs in.

DDS discovers peers over multicast on every interface unless told otherwise, and two test runs on
one machine would see each other's nodes.  So a process that starts rclpy for frida_bt's tests,
benches or Makefile targets has, before rclpy is imported:

* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` - what Jazzy/Kilted honour (the Kilted wheels ignore
  ``ROS_LOCALHOST_ONLY`` and bind every interface without it);
* ``ROS_LOCALHOST_ONLY=1`` - what Humble honours, for the same code on the robot;
* a ``ROS_DOMAIN_ID`` of its own, drawn at random once per session, so concurrent runs do not meet.

:func:`loopback_env` builds that environment for a child process; :func:`apply_loopback` sets it in
the current one; :func:`lease_domain` draws a domain no other frida_bt session on this machine holds;
:func:`check_isolated` refuses to start rclpy in a process that has neither the loopback range nor a
domain the user chose; :func:`end_process` ends a ROS child by its pid.  Nothing here imports rclpy.
"""

from __future__ import annotations

import fcntl
import os
import random
import signal
import subprocess
import tempfile
from collections.abc import Mapping, MutableMapping
from dataclasses import dataclass
from pathlib import Path

from frida_bt.errors import UsageError

DISCOVERY_RANGE_VAR = "ROS_AUTOMATIC_DISCOVERY_RANGE"
LOCALHOST_ONLY_VAR = "ROS_LOCALHOST_ONLY"
DOMAIN_VAR = "ROS_DOMAIN_ID"

# Domain ids whose DDS ports stay clear of Linux's ephemeral port range for every participant
# index (0-101 and 215-232); 0 is everyone's default, so a random pick skips it.
_SAFE_DOMAINS = tuple(range(1, 102)) + tuple(range(215, 233))


def random_domain(rng: random.Random | None = None) -> int:
    """Return a ROS domain id other than the default 0, drawn from ``rng`` (or the OS entropy)."""
    return (rng or random.SystemRandom()).choice(_SAFE_DOMAINS)


@dataclass
class DomainLease:
    """A ROS domain id held by this process through an advisory lock until :meth:`release` or exit."""

    domain: int
    lock_path: Path
    _fd: int

    def release(self) -> None:
        """Give the domain back (idempotent); exiting the process does the same."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


def lease_domain(rng: random.Random | None = None, *, lock_dir: Path | None = None) -> DomainLease:
    """Return a random domain that no other live process on this machine has leased.

    Two test sessions (or two pytest-xdist workers) that drew the same domain would see each other's
    servers; a lock file per domain id makes the draw exclusive.  The lock is not inherited by child
    processes and dies with this one, so a crashed session never holds a domain.

    Raises:
        RuntimeError: every safe domain id is leased.
    """
    rng = rng or random.SystemRandom()
    folder = Path(tempfile.gettempdir()) if lock_dir is None else lock_dir
    for domain in rng.sample(_SAFE_DOMAINS, len(_SAFE_DOMAINS)):
        path = folder / f"frida_bt-ros-domain-{domain}.lock"
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        return DomainLease(domain, path, fd)
    raise RuntimeError(f"all {len(_SAFE_DOMAINS)} ROS domain ids are leased by other processes")


def loopback_env(base: Mapping[str, str] | None = None, *, domain: int | None = None) -> dict[str, str]:
    """Return a copy of ``base`` (default ``os.environ``) with discovery confined to this machine.

    Args:
        base: the environment to start from.
        domain: the ``ROS_DOMAIN_ID`` to use; default: the one ``base`` has, else a random one.

    Returns:
        A new dict; ``base`` is not changed.
    """
    env = dict(os.environ if base is None else base)
    env[DISCOVERY_RANGE_VAR] = "LOCALHOST"
    env[LOCALHOST_ONLY_VAR] = "1"
    if domain is not None:
        env[DOMAIN_VAR] = str(domain)
    elif not env.get(DOMAIN_VAR, "").strip():
        env[DOMAIN_VAR] = str(random_domain())
    return env


def apply_loopback(environ: MutableMapping[str, str] | None = None, *, domain: int | None = None) -> int:
    """Set the loopback variables in ``environ`` (default ``os.environ``) and return the domain id.

    Call it before rclpy is imported: rcl reads the variables when a context starts.
    """
    target = os.environ if environ is None else environ
    env = loopback_env(target, domain=domain)
    for name in (DISCOVERY_RANGE_VAR, LOCALHOST_ONLY_VAR, DOMAIN_VAR):
        target[name] = env[name]
    return int(env[DOMAIN_VAR])


def is_loopback(environ: Mapping[str, str] | None = None) -> bool:
    """Return whether ``environ`` (default ``os.environ``) confines discovery to localhost."""
    env = os.environ if environ is None else environ
    return env.get(DISCOVERY_RANGE_VAR, "").strip().upper() == "LOCALHOST"


def check_isolated(environ: Mapping[str, str] | None = None) -> None:
    """Refuse to start rclpy in a process whose discovery would leave this machine by accident.

    Allowed: the loopback range (:func:`loopback_env`), or a ``ROS_DOMAIN_ID`` the user set on
    purpose (on the robot, where discovery over the robot's network is the point).

    Raises:
        UsageError: neither is set; the message names the variables to set.
    """
    env = os.environ if environ is None else environ
    if is_loopback(env) or env.get(DOMAIN_VAR, "").strip():
        return
    raise UsageError(
        f"refusing to start ROS 2 with discovery on every network interface: set {DISCOVERY_RANGE_VAR}=LOCALHOST"
        f" and {LOCALHOST_ONLY_VAR}=1 to stay on this machine, or set {DOMAIN_VAR} to the robot's domain on purpose"
    )


def end_process(proc: subprocess.Popen, grace: float) -> bool:
    """End ``proc`` by its own pid: SIGTERM, then SIGKILL after ``grace`` seconds; return whether it was killed.

    A ROS process gets the chance to shut its executor and context down (rclpy leaves a message and
    sometimes an RCLError when it cannot); one that does not end in time is killed, and then leaves
    Fast DDS shared-memory segments behind (``fastdds shm clean`` removes them).
    """
    if proc.poll() is not None:
        return False
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(grace)
        return False
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return True


require_isolation = check_isolated
"""The same check under the name the servers call it by."""
