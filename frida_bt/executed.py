"""The path a run took through its tree, from its trace: what ``frida-bt render TREE --trace TRACE`` draws.

A node's status in the drawing is how the trace last saw it end: SUCCESS, FAILURE,
RUNNING (the run ended while it ran) or INVALID (its parent stopped it while it ran; an
INVALID after a SUCCESS or FAILURE is only its parent resetting it, and keeps that end); a
node the trace never names never ran.  A branch choice (``is_one_of``, ``failure_is``...)
that failed answered "no" (:data:`ANSWERED_NO`): that is not a failure of the run.  The trace must be of the tree drawn: its
start record names the tree and lists every node path, and both must be the tree's
own, or the drawing would colour the wrong boxes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from frida_bt.errors import UsageError

ANSWERED_NO = "NO"
"""The drawn status of a branch choice whose last status was FAILURE: it answered "no"."""


def read_records(path: str | Path) -> list[tuple[int, dict[str, Any]]]:
    """Return (line number, record) of a JSONL trace; UsageError ``PATH:LINE: ...`` when it cannot be read."""
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as e:
        raise UsageError(f"--trace {path}: cannot be read ({e.strerror})") from None
    out = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            out.append((number, json.loads(line)))
        except json.JSONDecodeError as e:
            raise UsageError(f"{path}:{number}:{e.colno}: not a JSON record ({e.msg}); "
                             "hint: give a trace written by frida-bt run --trace") from None
    return out


def executed_statuses(trace_path: str | Path, tree_name: str, tree_paths: list[str]) -> dict[str, str]:
    """Return node path -> last recorded status, checked against the drawn tree's name and node paths."""
    records = read_records(trace_path)
    line, start = next(((n, r) for n, r in records if r.get("kind") == "start"), (1, None))
    if start is None:
        raise UsageError(f"{trace_path}:1: no start record, so no tree to match; "
                         "hint: give a trace written by frida-bt run --trace")
    _check_same_tree(f"{trace_path}:{line}", start, tree_name, tree_paths)
    statuses: dict[str, str] = {}
    for _, rec in records:
        for path, status in rec.get("status", {}).items() if rec.get("kind") == "tick" else ():
            if status != "INVALID" or statuses.get(path, "RUNNING") == "RUNNING":
                statuses[path] = status
    choices = {n["path"] for n in start.get("nodes", []) if n.get("choice")}
    return {path: ANSWERED_NO if path in choices and status == "FAILURE" else status
            for path, status in statuses.items()}


def _check_same_tree(where: str, start: dict[str, Any], tree_name: str, tree_paths: list[str]) -> None:
    traced = [n["path"] for n in start.get("nodes", [])]
    hint = f"hint: draw the tree the trace ran ({start.get('tree_file') or 'its tree_file'})"
    if start.get("tree") != tree_name:
        raise UsageError(f"{where}: the trace is of tree '{start.get('tree')}', not '{tree_name}'; {hint}")
    missing = [p for p in traced if p not in set(tree_paths)]
    extra = [p for p in tree_paths if p not in set(traced)]
    if missing or extra:
        first = (f"node '{missing[0]}' of the trace is not in the tree" if missing
                 else f"node '{extra[0]}' of the tree is not in the trace")
        raise UsageError(f"{where}: {first} ({len(missing)} of the trace's nodes missing, {len(extra)} new): "
                         f"the tree changed since the run; {hint}")
