"""The failure chain of a traced run: what ``frida-bt trace show --failed`` prints.

The chain runs from the tree's root down to the node the run's failure names
(``end.failure.node``, usually a leaf): each node with its type, the tick it
last failed and its last feedback, so the decorators and composites that
passed the failure up read top-down.  Children of a chain node that failed
after the chain's own child (the recoveries that were tried and failed too)
are listed under it.  The evidence follows: the failing node's feedback,
blackboard writes and the backend calls its last activation made, with their
outcomes.  When the run itself ended the tree (a timeout, a cancel), the
evidence is the leaves that were still running; when a decorator or composite
failed on its own account (a try_each out of candidates), the leaves under it
that failed in its last activation.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from frida_bt.timeline import head_lines, status_marks


EVIDENCE_LEAVES = 3
"""How many failed leaves under a failing decorator or composite get their evidence listed."""


def render_failure_chain(records: Iterable[dict[str, Any]]) -> str:
    """Render the failure chain of a trace, with its evidence, as text."""
    records = list(records)
    start = next((r for r in records if r.get("kind") == "start"), {"nodes": []})
    end = next((r for r in records if r.get("kind") == "end"), {})
    lines = head_lines(start, end)
    failure = end.get("failure")
    marks = status_marks(records)
    choices = {n["path"] for n in start.get("nodes", []) if n.get("choice")}
    if not failure:
        recovered = [p for p, m in marks.items()
                     if p not in choices and _is_leaf(p, marks) and any(letter == "F" for letter, _ in m)]
        lines.append(f"no failure chain: the run ended {end.get('status', 'without an end record')}"
                     + (f" ({len(recovered)} leaves failed on the way and were recovered)" if recovered else ""))
        return "\n".join(lines) + "\n"
    types = {n["path"]: n.get("type", "?") for n in start.get("nodes", [])}
    feedback = _last_feedback(records)
    lines.append("failure chain, root first (type, the tick it last failed, its last feedback):")
    lines += _chain_lines(failure["node"], marks, types, feedback)
    lines += _evidence(failure["node"], records, {p: m for p, m in marks.items() if p not in choices}, feedback)
    return "\n".join(lines) + "\n"


def _chain_lines(node: str, marks: dict[str, list[tuple[str, int]]], types: dict[str, str],
                 feedback: dict[str, str]) -> list[str]:
    parts = node.split("/")
    chain = ["/".join(parts[:i + 1]) for i in range(len(parts))]

    def rows(depth: int) -> list[tuple[str, str]]:
        path = chain[depth]
        out = [("  " * depth + parts[depth], _row(path, marks, types, feedback))]
        if depth + 1 == len(chain):
            return out
        below = chain[depth + 1]
        out += rows(depth + 1)
        # the parent's other children that failed after the chain's child: the recoveries it tried
        after = _last_failed(marks.get(below, []))
        for sibling in _children(path, marks):
            failed = _last_failed(marks[sibling])
            if sibling != below and failed is not None and after is not None and failed >= after:
                out.append(("  " * (depth + 1) + "+ " + sibling.rsplit("/", 1)[-1],
                            _row(sibling, marks, types, feedback) + "  (also failed)"))
        return out

    table = rows(0)
    width = max(len(label) for label, _ in table) + 2
    return [f"  {label:<{width}}{text}".rstrip() for label, text in table]


def _row(path: str, marks: dict[str, list[tuple[str, int]]], types: dict[str, str], feedback: dict[str, str]) -> str:
    m = marks.get(path, [])
    failed = _last_failed(m)
    times = sum(1 for letter, _ in m if letter == "F")
    when = "did not fail (ended by the run)" if failed is None else \
        f"F@{failed}" + (f" (failed {times} times)" if times > 1 else "")
    said = f"  {feedback[path]!r}" if path in feedback else ""
    return f"{types.get(path, '?'):<16} {when}{said}"


def _evidence(node: str, records: list[dict[str, Any]], marks: dict[str, list[tuple[str, int]]],
              feedback: dict[str, str]) -> list[str]:
    if not any(p.startswith(node + "/") for p in marks):
        return _activation(node, records, marks, feedback)
    leaves = [p for p in marks if p.startswith(node + "/") and _is_leaf(p, marks) and marks[p]]
    running = [p for p in leaves if marks[p][-1][0] == "R"]
    if running:  # the run stopped the tree (timeout, cancel): what was going on
        return [line for leaf in running for line in _activation(leaf, records, marks, feedback)]
    # a decorator or composite failed on its own account (try_each exhausted, a timeout): the leaves
    # under it that failed in its last activation, latest first
    first, last = _last_activation(marks.get(node, []) or [("F", 0)])
    failed = sorted((p for p in leaves if (t := _last_failed(marks[p])) is not None and first <= t <= last),
                    key=lambda p: -(_last_failed(marks[p]) or 0))
    if not failed:
        return [f"evidence: no leaf under {node} failed or was running when it ended"]
    out = [line for leaf in failed[:EVIDENCE_LEAVES] for line in _activation(leaf, records, marks, feedback)]
    if len(failed) > EVIDENCE_LEAVES:
        out.append(f"... and {len(failed) - EVIDENCE_LEAVES} more leaves under {node} failed in ticks {first}..{last}")
    return out


def _activation(path: str, records: list[dict[str, Any]], marks: dict[str, list[tuple[str, int]]],
                feedback: dict[str, str]) -> list[str]:
    """The feedback, writes and calls of ``path``'s last activation (its last start to its end)."""
    m = marks.get(path, [])
    if not m:
        return [f"evidence at {path}: it never ticked"]
    first, last = _last_activation(m)
    span = f"tick {first}" if first == last else f"ticks {first}..{last}"
    if m[-1][0] == "R":
        span = f"running since tick {first}"
    out = [f"evidence at {path} ({span}):"]
    if path in feedback:
        out.append(f"  feedback {feedback[path]}")
    attributed = any("node" in c for r in records for c in r.get("calls", []))
    for rec in records:
        tick = rec.get("tick")
        in_span = rec.get("kind") == "tick" and first <= tick <= last
        if not in_span and rec.get("kind") != "end":
            continue
        if in_span and tick == last:
            out += [f"  write    {w['key']} = {w['value']}  [tick {tick}]" for w in rec.get("bb", [])
                    if w["key"] == "last_failure"]
        for c in rec.get("calls", []):
            if (c.get("node") == path) if attributed else in_span:
                args = f"({c['args']})" if "args" in c else ""
                where = f"tick {tick}" if in_span else "at the end"
                out.append(f"  call     {c['backend']}.{c['method']}{args} -> {c['outcome']}  [{where}]")
    if not attributed:
        out.append("  (this trace does not say which node made each call: every call of those ticks is listed)")
    return out


def _last_activation(m: list[tuple[str, int]]) -> tuple[int, int]:
    """(first tick, last tick) of the last activation in a node's marks: its last R up to how it ended.

    A stop by the parent after the node ended (``-@4`` after ``F@3``) is not an activation of its own.
    """
    while len(m) > 1 and m[-1][0] == "-":
        m = m[:-1]
    last = m[-1][1]
    if m[-1][0] == "R" or len(m) < 2 or m[-2][0] != "R":
        return last, last
    return m[-2][1], last


def _last_failed(m: list[tuple[str, int]]) -> int | None:
    return next((tick for letter, tick in reversed(m) if letter == "F"), None)


def _children(path: str, marks: dict[str, list[tuple[str, int]]]) -> list[str]:
    depth = path.count("/") + 1
    return [p for p in marks if p.startswith(path + "/") and p.count("/") == depth]


def _is_leaf(path: str, marks: dict[str, list[tuple[str, int]]]) -> bool:
    return not any(p.startswith(path + "/") for p in marks)


def _last_feedback(records: list[dict[str, Any]]) -> dict[str, str]:
    out: dict[str, str] = {}
    for rec in records:
        out.update(rec.get("feedback", {}))
    return out
