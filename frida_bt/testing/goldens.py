"""Golden files: text a test produces, compared with a stored copy beside the test.

Goldens are plain text under ``__goldens__/`` next to the test file, so a
reviewer reads a changed render or trace in the diff of the commit that
changed it.  On drift the failure shows a unified diff; running pytest with
``--update-goldens`` rewrites them instead.  A missing golden is a failure
(so CI never passes on nothing) unless updating.
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path
from typing import Any

GOLDEN_DIR = "__goldens__"
UPDATE_FLAG = "--update-goldens"
MAX_DIFF_LINES = 120


class GoldenMismatch(AssertionError):
    """The produced text differs from the golden file (or the golden is missing)."""


def safe_name(name: str) -> str:
    """Return ``name`` usable as a file name (letters, digits, '._-' kept)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "golden"


class Goldens:
    """Compare texts with the golden files of one directory."""

    def __init__(self, directory: Path, update: bool = False) -> None:
        """``directory`` holds the goldens; ``update`` rewrites instead of comparing."""
        self.directory = directory
        self.update = update
        self.written: list[Path] = []

    def check(self, name: str, text: str) -> Path:
        """Compare ``text`` with golden ``name``; raise GoldenMismatch with a diff on drift."""
        text = text if text.endswith("\n") else text + "\n"
        path = self.directory / safe_name(name)
        old = path.read_text() if path.exists() else None
        if old == text:
            return path
        if self.update:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            self.written.append(path)
            return path
        if old is None:
            raise GoldenMismatch(f"golden {path} does not exist; run pytest {UPDATE_FLAG} to write it")
        raise GoldenMismatch(f"output differs from golden {path} (run pytest {UPDATE_FLAG} to accept):\n"
                             + diff(old, text, str(path)))


def diff(old: str, new: str, name: str) -> str:
    """Return a unified diff golden -> produced, cut to MAX_DIFF_LINES lines."""
    lines = list(difflib.unified_diff(old.splitlines(), new.splitlines(), f"{name} (golden)", f"{name} (produced)",
                                      lineterm=""))
    if len(lines) > MAX_DIFF_LINES:
        lines = lines[:MAX_DIFF_LINES] + [f"... {len(lines) - MAX_DIFF_LINES} more diff lines"]
    return "\n".join(lines)


def trace_text(records: list[dict[str, Any]]) -> str:
    """Serialise trace records for a golden: one event per line (see :func:`frida_bt.trace.dump_text`)."""
    from frida_bt.trace import dump_text

    return dump_text(records)
