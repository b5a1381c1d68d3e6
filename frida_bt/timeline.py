"""Reading traces back: the tree timeline of ``frida-bt trace show`` and the text form of golden traces.

A trace (see :mod:`frida_bt.trace`) is JSONL: a ``start`` record with the
tree's nodes, one ``tick`` record per tick, an ``end`` record with the result.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

_MARK = {"RUNNING": "R", "SUCCESS": "S", "FAILURE": "F", "INVALID": "-"}

LEGEND = ("legend: R@3 running from tick 3, S success, F failure, - stopped by its parent (INVALID); "
          "S@1..466 = S on every tick from 1 to 466")
"""The line under a timeline's head that says what its marks mean."""

GOLDEN_DIGITS = 6
"""Significant digits of the floats in a golden trace's start and end lines.

Full repr digits differ between machines in the last place (another CPU, BLAS
or numpy 2.x gives 0.49993016550266595 for 0.49993016550266584); six digits
are far above any tolerance a test asserts and far below that noise.
"""

ZERO_BELOW = 1e-9
"""Floats smaller than this in magnitude (a nanometre, a nanoradian) are written as 0 in
goldens and summaries: an exact 0 on one machine is often 1e-17 on another."""


RUN_OPTION_KEYS = ("trace_format", "tree_file", "tree_files", "scene", "scene_sha256", "inject", "max_sim_time",
                   "search_path", "inputs", "realtime", "gui")
"""Start-record fields a golden leaves out: they say how to re-run the run (``frida-bt replay``), not what it
did, and hold this machine's paths and the tree files' hashes, which change with every edit of a comment."""


def read_trace(path: str | Path) -> list[dict[str, Any]]:
    """Return the records of a JSONL trace file."""
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def render_timeline(records: Iterable[dict[str, Any]], *, ticks: bool = False, every_node: bool = False) -> str:
    """Render a trace as the tree with each node's status changes (``R@3`` = RUNNING at tick 3).

    A subtree that never ticked is one line with its node count (a pick that took
    the GPD path would otherwise list the whole cutlery branch); ``every_node``
    lists each of its nodes.  With ``ticks`` the per-tick events (blackboard
    writes, backend calls, feedback) follow.
    """
    records = list(records)
    start = next((r for r in records if r.get("kind") == "start"), {"nodes": []})
    end = next((r for r in records if r.get("kind") == "end"), {})
    changes = {path: fold_marks(marks) for path, marks in status_marks(records).items()}
    width = max((len(_label(p)) for p in changes), default=10) + 2
    lines = head_lines(start, end) + [LEGEND]
    lines += _node_lines(changes, width, every_node)
    if ticks:
        lines += list(_tick_lines(records))
    return "\n".join(lines) + "\n"


def head_lines(start: dict[str, Any], end: dict[str, Any]) -> list[str]:
    """Return the outcome line and, for a failed run, the failure line."""
    lines = [f"{start.get('tree', '?')}: {end.get('status', '?')} after {end.get('ticks', '?')} ticks, "
             f"{end.get('sim_time_s', '?')} s sim"]
    if end.get("failure"):
        f = end["failure"]
        lines.append(f"failure: {f['kind']}/{f['code']} at {f['node']}: {f['message']}")
    return lines


def status_marks(records: Iterable[dict[str, Any]]) -> dict[str, list[tuple[str, int]]]:
    """Return each node's status changes as (letter, tick), nodes in the start record's order."""
    marks: dict[str, list[tuple[str, int]]] = {}
    for rec in records:
        if rec.get("kind") == "start":
            marks.update({n["path"]: [] for n in rec.get("nodes", [])})
        elif rec.get("kind") == "tick":
            for path, status in rec.get("status", {}).items():
                marks.setdefault(path, []).append((_MARK.get(status, "?"), rec["tick"]))
    return marks


def fold_marks(marks: list[tuple[str, int]]) -> list[str]:
    """Return ``marks`` as text, a run of one letter on consecutive ticks as a span (``S@1..466``)."""
    out: list[str] = []
    i = 0
    while i < len(marks):
        letter, first = marks[i]
        j = i
        while j + 1 < len(marks) and marks[j + 1] == (letter, marks[j][1] + 1):
            j += 1
        last = marks[j][1]
        out.append(f"{letter}@{first}" if j == i else f"{letter}@{first}..{last}")
        i = j + 1
    return out


def dump_text(records: Iterable[dict[str, Any]]) -> str:
    """Render every record as text, one event per line, runs of quiet ticks folded (for golden files).

    Unlike JSONL, a change to one node's status or one backend call changes one line, so a golden's
    diff shows exactly what changed.
    """
    lines: list[str] = []
    quiet: list[dict[str, Any]] = []

    def fold() -> None:
        if quiet:
            first, last = quiet[0], quiet[-1]
            span = f"tick {first['tick']}" if first is last else f"ticks {first['tick']}-{last['tick']}"
            lines.append(f"{span} t={first['t']}..{last['t']}: no change")
            quiet.clear()

    for rec in records:
        kind = rec.get("kind")
        if kind == "tick" and len(rec) <= 3:
            quiet.append(rec)
            continue
        fold()
        if kind == "start":
            head = {k: v for k, v in rec.items() if k not in ("kind", "nodes", *RUN_OPTION_KEYS)}
            lines.append("start " + json.dumps(rounded(head), sort_keys=True))
        elif kind == "tick":
            lines.append(f"tick {rec['tick']} t={rec['t']}")
            lines += [line[1:] for line in _events(rec)]
        else:
            body = {k: v for k, v in rec.items() if k not in ("kind", "status_changes", "calls")}
            lines.append("end " + json.dumps(rounded(body), sort_keys=True))
            lines += [f"  {status:<8} {path}" for path, status in rec.get("status_changes", {}).items()]
            lines += [line[1:] for line in _call_lines(rec)]
    fold()
    return "\n".join(lines) + "\n"


def rounded(value: Any, digits: int = GOLDEN_DIGITS) -> Any:
    """Return ``value`` with every float in it rounded to ``digits`` significant digits (dicts, lists kept)."""
    if isinstance(value, float):
        return 0.0 if abs(value) < ZERO_BELOW else float(f"{value:.{digits}g}")
    if isinstance(value, dict):
        return {k: rounded(v, digits) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [rounded(v, digits) for v in value]
    return value


def _node_lines(changes: dict[str, list[str]], width: int, every_node: bool) -> list[str]:
    lines: list[str] = []
    folded: str | None = None  # the never-ticked subtree being folded
    for path, marks in changes.items():
        if folded is not None and path.startswith(folded + "/"):
            continue
        folded = None
        if marks:
            lines.append(f"{_label(path):<{width}}{' '.join(marks)}")
            continue
        inside = sum(1 for p in changes if p.startswith(path + "/"))
        if every_node or not inside:
            lines.append(f"{_label(path):<{width}}(never ticked)")
        else:
            lines.append(f"{_label(path):<{width}}(never ticked, nor the {inside} nodes below)")
            folded = path
    return lines


def _label(path: str) -> str:
    depth = path.count("/")
    return "  " * depth + path.rsplit("/", 1)[-1]


def _tick_lines(records: list[dict[str, Any]]) -> Iterator[str]:
    for rec in records:
        if rec.get("kind") != "tick" or len(rec) <= 3:
            continue
        yield f"-- tick {rec['tick']} t={rec['t']}"
        yield from _events(rec)


def _events(rec: dict[str, Any]) -> Iterator[str]:
    for path, status in rec.get("status", {}).items():
        yield f"   {status:<8} {path}"
    for path, msg in rec.get("feedback", {}).items():
        yield f"   feedback {path}: {msg}"
    for w in rec.get("bb", []):
        yield f"   write    {w['key']} = {w['value']}"
    yield from _call_lines(rec)


def _call_lines(rec: dict[str, Any]) -> Iterator[str]:
    for c in rec.get("calls", []):
        args = f"({c['args']})" if "args" in c else ""
        ms = f" [{c['ms']} ms]" if "ms" in c else ""
        yield f"   call     {c['backend']}.{c['method']}{args} -> {c['outcome']}{ms}"
