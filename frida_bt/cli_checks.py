"""Checks of command-line input made before a run starts, each a UsageError (exit 2) with a hint.

Output paths are checked before the run so that a finished result is never
lost to a missing directory or a full device at the end.
"""

from __future__ import annotations

import errno
import math
import os
import stat
from pathlib import Path

from frida_bt.errors import UsageError

MAX_SEED = 2**32 - 1
"""Seeds go to numpy and to the scene generator; pybullet and most tools take 32-bit seeds."""


def check_seed(seed: int, flag: str = "--seed") -> None:
    """A seed is a whole number in 0..2**32-1."""
    if not 0 <= seed <= MAX_SEED:
        raise UsageError(f"{flag} {seed}: a seed is a whole number from 0 to {MAX_SEED}; hint: --seed 0")


def check_max_sim_time(seconds: float) -> None:
    """The run's time limit is a positive, finite number of seconds."""
    if not math.isfinite(seconds) or seconds <= 0:
        raise UsageError(f"--max-sim-time {seconds:g}: the limit must be a positive number of seconds; "
                         "hint: --max-sim-time 600")


def check_param_args(args: list[str]) -> None:
    """Each ``k=v`` has a value and names its param once."""
    seen: set[str] = set()
    for arg in args:
        key, sep, value = arg.partition("=")
        if not sep:
            continue  # the tree's own parser explains a missing '='
        if not value.strip():
            raise UsageError(f"param '{key}' has an empty value in '{arg}'; hint: {key}=VALUE, or leave it out "
                             "for its default")
        if key in seen:
            raise UsageError(f"param '{key}' is given twice; hint: give each param once")
        seen.add(key)


def check_output(path: str | Path | None, flag: str) -> None:
    """Fail now if ``path`` cannot be written at the end of the run ('-' and None are not files)."""
    if path is None or str(path) == "-":
        return
    target = Path(path)
    parent = target.parent
    if target.is_dir():
        raise UsageError(f"{flag} {target}: is a directory; hint: give a file name, e.g. {target / 'out'}")
    if not parent.is_dir():
        blocker = _first_file(parent)
        if blocker is not None:
            raise UsageError(f"{flag} {target}: {blocker} is a file, not a directory; hint: choose another path")
        raise UsageError(f"{flag} {target}: directory {parent} does not exist; hint: mkdir -p {parent}")
    if target.exists() and not stat.S_ISREG(target.stat().st_mode):
        _probe_device(target, flag)
    elif not os.access(target if target.exists() else parent, os.W_OK):
        raise UsageError(f"{flag} {target}: not writable (permission denied)")


def _first_file(parent: Path) -> Path | None:
    """The first ancestor of an output path that exists but is not a directory, if any."""
    for p in [*reversed(parent.parents), parent]:
        if p.exists() and not p.is_dir():
            return p
    return None


def _probe_device(target: Path, flag: str) -> None:
    """Write one byte to a device (/dev/null takes it, /dev/full refuses it)."""
    try:
        with open(target, "wb", buffering=0) as f:
            f.write(b"\n")
    except OSError as e:
        reason = "the device is full" if e.errno == errno.ENOSPC else (e.strerror or str(e))
        raise UsageError(f"{flag} {target}: cannot be written ({reason})") from None
