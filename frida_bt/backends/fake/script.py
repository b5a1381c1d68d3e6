"""The fake backends' script: scripted outcomes and latencies per backend call.

See the package docstring (``frida_bt.backends.fake``) for the grammar.
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from frida_bt.backends.caller import Caller, current
from frida_bt.errors import UsageError
from frida_bt.registry import suggest
from frida_bt.types import Code

CALLS = (
    "detect", "pick_cloud", "place_cloud", "flat_grasp", "rim_grasp",
    "grasps",
    "place_points", "snap_to_plane",
    "move_joints", "move_to_pose", "guarded_descent", "add_objects", "remove_objects",
    "attach", "detach", "clear_octomap", "update_octomap",
    "open", "close", "state",
)
"""Every scriptable call: the Protocol method names."""

ALIASES = {
    "close_gripper": "close", "open_gripper": "open", "gripper_state": "state",
    "cluster": "pick_cloud", "cluster_object": "pick_cloud", "place_perception": "place_cloud",
    "generate_grasps": "grasps", "heatmap_place": "place_points",
    "add_collision_objects": "add_objects", "remove_collision_objects": "remove_objects",
    "attach_object": "attach", "detach_object": "detach",
}
"""Leaf names accepted for the call they make."""

KINDS = ("ok", "miss", "slip", "far", "raise", "hang", "fail")

MAX_REPEAT = 10_000
"""Largest ``*N``: the last outcome repeats forever anyway, and a list this long is already
far more calls than any run makes (a huge N would only exhaust memory)."""

KNOWN_CODES = tuple(sorted(v for k, v in vars(Code).items() if k.isupper() and isinstance(v, str)))

_OUTCOME = re.compile(r"^(?P<kind>[a-z]+)(?::(?P<code>[A-Z_][A-Z0-9_]*))?"
                      r"(?:(?:\*(?P<n>\d+))|(?:~(?P<lat>\d+(?:\.\d*)?|\.\d+)))*$")


@dataclass(frozen=True)
class Outcome:
    """One scripted call result: kind (ok, miss, slip, far, raise, hang, fail), code, latency in sim s."""

    kind: str = "ok"
    code: str = ""
    latency: float | None = None
    """None: the call's default latency."""


def _parse_outcome(text: str, where: str) -> list[Outcome]:
    token = text.strip()
    m = _OUTCOME.match(token)
    if not m or m.group("kind") not in KINDS:
        raise UsageError(f"fake script: bad outcome '{token}' for {where}; "
                         f"expected KIND[:CODE][*N][~SECONDS] with KIND one of {', '.join(KINDS)}")
    kind, code = m.group("kind"), m.group("code") or ""
    if (kind == "fail") != bool(code):
        raise UsageError(f"fake script: '{token}' for {where}: 'fail' needs a code (fail:PLAN_FAILED), "
                         "other kinds take none")
    if code and code not in KNOWN_CODES:
        hint = suggest(code, list(KNOWN_CODES))
        raise UsageError(f"fake script: unknown failure code '{code}' in '{token}' for {where}"
                         + (f"; {hint}" if hint else "") + f" known: {', '.join(KNOWN_CODES)}")
    count = int(re.findall(r"\*(\d+)", token)[-1]) if "*" in token else 1
    if not 1 <= count <= MAX_REPEAT:
        raise UsageError(f"fake script: '{token}' for {where}: *N repeats an outcome 1 to {MAX_REPEAT} times; "
                         f"hint: the last outcome repeats by itself ('{kind}' alone means every call)")
    lats = re.findall(r"~(\d+(?:\.\d*)?|\.\d+)", token)
    latency = float(lats[-1]) if lats else None
    return [Outcome(kind, code, latency)] * count


_SELECTOR = re.compile(r"^[A-Za-z_][A-Za-z0-9_.-]*(/[A-Za-z_][A-Za-z0-9_.-]*)*$")


def canonical(name: str) -> str:
    """Return the Protocol call for ``name`` (a call or a leaf alias); UsageError when unknown."""
    name = ALIASES.get(name.strip(), name.strip())
    if name not in CALLS:
        hint = suggest(name, list(CALLS) + list(ALIASES))
        raise UsageError(f"fake script: unknown call '{name}'" + (f"; {hint}" if hint else "")
                         + f" known: {', '.join(CALLS)}")
    return name


def entry_key(name: str) -> str:
    """Return the call an entry names, or the entry as a node selector (checked against the tree later)."""
    name = ALIASES.get(name.strip(), name.strip())
    if name in CALLS:
        return name
    if not _SELECTOR.match(name):
        raise UsageError(f"fake script: '{name}' is neither a call ({', '.join(CALLS)}) nor a node "
                         "(a node's name, its path or its last segments such as take/lift, or a leaf name)")
    return name


def parse(script: str | Mapping[str, Any] | None) -> tuple[dict[str, list[Outcome]], dict[str, Any]]:
    """Parse a script string or dict into (outcomes per call, extra options such as objects)."""
    if script is None or script == "":
        return {}, {}
    if isinstance(script, str):
        entries: dict[str, Any] = {}
        for part in (p.strip() for p in script.split(";")):
            if not part:
                raise UsageError(f"fake script '{script}': an empty entry between ';'; hint: CALL=OUTCOMES;CALL=OUTCOMES")
            if "=" not in part:
                raise UsageError(f"fake script: '{part}' is not CALL=OUTCOMES")
            call, outcomes = part.split("=", 1)
            if call.strip() in entries:
                raise UsageError(f"fake script: '{call.strip()}' is scripted twice; hint: one entry per call, "
                                 "its outcomes separated by ','")
            entries[call.strip()] = outcomes
        options: dict[str, Any] = {}
    else:
        options = {k: v for k, v in script.items() if k != "calls"}
        entries = dict(script.get("calls", {}))
    calls: dict[str, list[Outcome]] = {}
    for call, outcomes in entries.items():
        name = entry_key(call)
        texts = outcomes.split(",") if isinstance(outcomes, str) else list(outcomes)
        calls[name] = [o for t in texts for o in _parse_outcome(str(t), name)]
    return calls, options


class Script:
    """Hands out each call's outcomes in call order; the last one repeats; unscripted calls are 'ok'.

    An entry that names a node (its name, path or last path segments, or a leaf name such as
    ``object_in_gripper``) instead of a call applies to the calls that node makes, whatever they
    are; the most specific entry for the calling node wins over an entry for the call.
    """

    def __init__(self, calls: Mapping[str, list[Outcome]], latency: Mapping[str, float] | None = None) -> None:
        self._calls = {k: list(v) for k, v in calls.items() if k in CALLS}
        self._nodes = {k: list(v) for k, v in calls.items() if k not in CALLS}
        self._latency = {canonical(k): float(v) for k, v in (latency or {}).items()}
        self._quiet = False
        self.counts: dict[str, int] = {}
        """How often each call (and each node entry) has been used."""

    def next(self, call: str) -> Outcome:
        """Return the outcome of the next ``call`` (by the node calling now, see :mod:`frida_bt.backends.caller`)."""
        if self._quiet:
            return Outcome(latency=0.0)
        key = self._node_entry() or call
        queue = self._nodes.get(key) or self._calls.get(call)
        n = self.counts.get(key, 0)
        self.counts[key] = n + 1
        if key != call:
            self.counts[call] = self.counts.get(call, 0) + 1
        outcome = (queue[min(n, len(queue) - 1)] if queue else Outcome())
        if outcome.latency is None:
            outcome = Outcome(outcome.kind, outcome.code, self._latency.get(call, 0.0))
        return outcome

    @contextlib.contextmanager
    def unscripted(self) -> Iterator[None]:
        """Read the backends without using up the script (the runtime's look at the robot's state)."""
        self._quiet = True
        try:
            yield
        finally:
            self._quiet = False

    def check_nodes(self, nodes: list[tuple[str, str]]) -> None:
        """UsageError for a node entry that names none of ``nodes`` ((path, leaf name) of the tree's leaves)."""
        callers = [Caller(path, leaf) for path, leaf in nodes]
        for selector in self._nodes:
            if not any(c.matches(selector) for c in callers):
                names = sorted({p.rsplit("/", 1)[-1] for p, _ in nodes} | {leaf for _, leaf in nodes} | set(CALLS))
                hint = suggest(selector.rsplit("/", 1)[-1], names)
                raise UsageError(f"--inject: '{selector}' names no call and no node of the tree"
                                 + (f"; {hint}" if hint else "")
                                 + "; hint: a call, a leaf name, or a node's name or path (take/lift)")

    def _node_entry(self) -> str | None:
        if not self._nodes:
            return None
        caller = current()
        if caller is None:
            return None
        best, found = 0, None
        for selector in self._nodes:
            score = caller.matches(selector)
            if score > best:
                best, found = score, selector
        return found
