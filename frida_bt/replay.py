"""Re-run the run a trace records and check that it does the same: ``frida-bt replay TRACE``.

The trace's start record holds the run: the tree file and the hashes of it and
its includes, params, seed, backend, scene, injected faults and the other run
options (:func:`frida_bt.trace.run_options`).  A replay runs that again with a
fresh trace and compares the two record by record, after dropping what is
expected to differ (wall times: calls' ``ms``, the end's ``wall_time_s`` and
``phases``) and rounding floats to :data:`frida_bt.timeline.GOLDEN_DIGITS`
significant digits (another CPU or numpy moves the last digits).  The first
difference is named by record, tick, node and field.

A trace that cannot be replayed raises :class:`NotReplayable` (a UsageError:
exit 2): a start record without the run options (written before traces held
them), a run on backends the caller built, a run given blackboard inputs, a
tree file that is gone or changed since.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from frida_bt.errors import UsageError
from frida_bt.timeline import rounded

NEEDED = ("tree_file", "tree_files", "backend", "params", "seed", "scene", "inject", "max_sim_time",
          "search_path", "inputs")
"""Start-record fields a replay needs."""

WALL_FIELDS = {"tick": (), "end": ("wall_time_s", "phases"), "start": ()}
"""Fields that hold wall times, dropped before comparing (calls' ``ms`` too)."""


class NotReplayable(UsageError):
    """The trace does not hold (or no longer matches) what a replay needs."""


@dataclass(frozen=True)
class Difference:
    """The first place where the replay's trace differs from the recorded one."""

    index: int
    """0-based record number (0 is the start record)."""
    kind: str
    tick: int | None
    node: str | None
    field: str
    recorded: Any
    replayed: Any

    def __str__(self) -> str:
        where = f"tick {self.tick}" if self.tick is not None else f"the {self.kind} record"
        node = f", node {self.node}" if self.node else ""
        return (f"first difference at {where} (record {self.index}){node}, field {self.field}: "
                f"recorded {_show(self.recorded)}, replayed {_show(self.replayed)}")


@dataclass(frozen=True)
class Replay:
    """A replay's outcome: the run's result and the first difference (None: the traces match)."""

    result: Any
    records: list[dict[str, Any]]
    difference: Difference | None

    @property
    def matches(self) -> bool:
        """Whether the replay did what the trace records."""
        return self.difference is None


def replay(trace_path: str | Path, recorded: list[dict[str, Any]]) -> Replay:
    """Run the run that ``recorded`` (read from ``trace_path``) holds again and compare the traces."""
    from frida_bt.runtime import run
    from frida_bt.trace import Trace

    start = check_replayable(trace_path, recorded)
    fresh = Trace(None, timings=False)
    result = run(Path(start["tree_file"]), params_of(start), backends=start["backend"], seed=start["seed"],
                 scene=start["scene"], inject=start["inject"], max_sim_time=start["max_sim_time"],
                 search_path=start["search_path"], trace=fresh)
    return Replay(result, fresh.records, first_difference(recorded, fresh.records))


def check_replayable(trace_path: str | Path, records: list[dict[str, Any]]) -> dict[str, Any]:
    """Return the start record, or raise NotReplayable saying why the trace cannot be replayed."""
    start = records[0] if records and records[0].get("kind") == "start" else None
    if start is None:
        raise NotReplayable(f"{trace_path}: no start record, so nothing says what ran")
    missing = [k for k in NEEDED if k not in start]
    if missing:
        raise NotReplayable(f"{trace_path}: the start record has no {', '.join(missing)} (a trace written before "
                            "traces held their run options); run the tree again with --trace to get one")
    if start["tree_file"] is None or start["backend"] == "custom":
        raise NotReplayable(f"{trace_path}: the run was given a loaded tree or ready backends (backend "
                            f"'{start['backend']}'), which a trace cannot rebuild")
    if start["inputs"]:
        raise NotReplayable(f"{trace_path}: the run was given blackboard inputs ({', '.join(start['inputs'])}), "
                            "whose values a trace does not hold")
    _check_tree_files(trace_path, Path(start["tree_file"]), start["tree_files"])
    if start.get("scene_sha256"):
        _check_file(trace_path, "scene", Path(start["scene"]), start["scene_sha256"])
    return start


def _check_tree_files(trace_path: str | Path, top: Path, hashes: dict[str, str]) -> None:
    for rel, digest in hashes.items():
        _check_file(trace_path, "tree", (top.parent / rel).resolve(), digest)


def _check_file(trace_path: str | Path, what: str, path: Path, digest: str) -> None:
    from frida_bt.trace import file_sha256

    if not path.is_file():
        raise NotReplayable(f"{trace_path}: {what} file {path} is gone; the run cannot be repeated without it")
    now = file_sha256(path)
    if now != digest:
        raise NotReplayable(f"{trace_path}: {what} file {path} changed since the trace was written "
                            f"(sha256 {digest[:12]}… then, {now[:12]}… now); a replay would run another {what}")


def params_of(start: dict[str, Any]) -> dict[str, Any]:
    """The run's params as load_tree takes them (JSON lists back to tuples, as the CLI types them)."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in start["params"].items()}


def normalised(rec: dict[str, Any]) -> dict[str, Any]:
    """Return ``rec`` without wall times, floats rounded to the golden digits."""
    kind = rec.get("kind", "")
    out = {k: v for k, v in rec.items() if k not in WALL_FIELDS.get(kind, ())}
    if "calls" in out:
        out["calls"] = [{k: v for k, v in c.items() if k != "ms"} for c in out["calls"]]
    result: dict[str, Any] = rounded(out)
    return result


def first_difference(recorded: list[dict[str, Any]], replayed: list[dict[str, Any]]) -> Difference | None:
    """Return where the replayed records first differ from the recorded ones, or None."""
    for i in range(max(len(recorded), len(replayed))):
        old = normalised(recorded[i]) if i < len(recorded) else None
        new = normalised(replayed[i]) if i < len(replayed) else None
        if old == new:
            continue
        if old is None or new is None or old.get("kind") != new.get("kind"):  # one run went on longer
            present = old if old is not None else new
            assert present is not None
            tick = (old or {}).get("tick", (new or {}).get("tick"))
            return Difference(i, present.get("kind", "?"), tick, None, "record", _brief(old), _brief(new))
        return _differing_field(i, old, new)
    return None


def _differing_field(i: int, old: dict[str, Any], new: dict[str, Any]) -> Difference:
    kind, tick = old.get("kind", "?"), old.get("tick")
    for key in [*old, *(k for k in new if k not in old)]:
        a, b = old.get(key), new.get(key)
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict) and key in ("status", "feedback", "status_changes"):
            path = next(p for p in [*a, *(p for p in b if p not in a)] if a.get(p) != b.get(p))
            return Difference(i, kind, tick, path, key, a.get(path), b.get(path))
        if isinstance(a, list) and isinstance(b, list):
            j = next(j for j in range(max(len(a), len(b))) if j >= len(a) or j >= len(b) or a[j] != b[j])
            item = a[j] if j < len(a) else b[j]
            node = item.get("node") if isinstance(item, dict) else None
            return Difference(i, kind, tick, node, f"{key}[{j}]", a[j] if j < len(a) else None,
                              b[j] if j < len(b) else None)
        return Difference(i, kind, tick, None, key, a, b)
    raise AssertionError("records differ but no field does")  # unreachable: old != new


def _brief(rec: dict[str, Any] | None) -> str:
    if rec is None:
        return "no record"
    kind = str(rec.get("kind"))
    tick = f" (tick {rec['tick']})" if "tick" in rec else ""
    return ("an " if kind[:1] in "aeiou" else "a ") + f"{kind} record{tick}"


def _show(value: Any) -> str:
    return "nothing" if value is None else (value if isinstance(value, str) else repr(value))
