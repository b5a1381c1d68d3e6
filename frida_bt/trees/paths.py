"""Where tree files are found: the packaged trees by name, and the search path.

The trees frida ships (pick, place, pour, cutlery, ...) are reachable from
anywhere as ``frida:<file>``: ``frida-bt run frida:pick.yaml`` and
``include: {tree: frida:pick.yaml}``.  In a checkout they are the repo's
``trees/`` folder; an installed wheel carries the same files as
``frida_bt/tree_files/`` (``setup.py`` maps the one onto the other, so the
files are not copied in the repo).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

PACKAGED_PREFIX = "frida:"
"""The prefix that names a packaged tree: ``frida:pick.yaml``."""

_HERE = Path(__file__).resolve().parent


def packaged_dir() -> Path:
    """Return the directory of the packaged trees (installed copy first, else the checkout's ``trees/``)."""
    installed = _HERE.parent / "tree_files"
    return installed if installed.is_dir() else _HERE.parent.parent / "trees"


def is_packaged(name: str | Path) -> bool:
    """Whether ``name`` is written ``frida:<file>``."""
    return str(name).startswith(PACKAGED_PREFIX)


def tree_file(name: str | Path) -> Path:
    """Return the file a tree argument names: ``frida:<file>`` in the packaged trees, else the path itself."""
    text = str(name)
    if is_packaged(text):
        return packaged_dir() / text[len(PACKAGED_PREFIX):]
    return Path(name)


def packaged_names() -> list[str]:
    """Return ``frida:<file>`` for every packaged tree, sorted."""
    return sorted(PACKAGED_PREFIX + p.name for p in packaged_dir().glob("*.yaml"))


def search_dirs(search_path: Sequence[str | Path]) -> list[Path]:
    """Return the search path's directories as Paths (``frida:`` names the packaged folder)."""
    return [packaged_dir() if str(d) == PACKAGED_PREFIX else Path(d) for d in search_path]
