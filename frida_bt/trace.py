"""Tick-by-tick traces of a run, as JSONL, and their rendering back into a timeline.

One record per tick: the tick number, sim time, the nodes whose status
changed (by stable path), changed feedback messages, blackboard writes (key
relative to the run's namespace, short value summary) and backend calls
(backend, method, short argument summary, outcome and, unless the trace is
meant for snapshots, wall milliseconds).  A ``start`` record lists the tree's
nodes and an ``end`` record holds the result.

Statuses come from a visitor that sees each node as it is ticked, not from
``.status`` read after the tick (py_trees#132: a node ticked twice in one tick
or stopped by its parent would be misreported); nodes stopped without being
ticked are found by a scan for those that went INVALID.  Blackboard writes
come from py_trees' activity stream; backend calls from a thin proxy around
each task backend.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import py_trees

from frida_bt.backends.bundle import TASK_BACKENDS  # the backends whose calls a trace records
from frida_bt.timeline import ZERO_BELOW, dump_text, read_trace, render_timeline

SUMMARY_LIMIT = 120
"""Longest value or argument summary in characters."""


# --------------------------------------------------------------------------- summaries


def summarize(value: Any, limit: int = SUMMARY_LIMIT) -> str:
    """Return a short, deterministic text for ``value`` (no ids, floats to 4 significant digits, tiny ones 0)."""
    text = _short(value, depth=0)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _short(v: Any, depth: int) -> str:
    if isinstance(v, float):
        return "0" if abs(v) < ZERO_BELOW else f"{v:.4g}"
    if isinstance(v, enum.Enum):
        return str(v.value)
    if v is None or isinstance(v, (bool, int, str)):
        return repr(v)
    if hasattr(v, "shape") and hasattr(v, "dtype"):
        return f"array{tuple(v.shape)}"
    if depth >= 3:
        return f"{type(v).__name__}(…)" if dataclasses.is_dataclass(v) else "…"
    if isinstance(v, (tuple, list)):
        items = [_short(x, depth + 1) for x in v[:3]]
        more = f", …{len(v)} items" if len(v) > 3 else ""
        return "(" + ", ".join(items) + more + ")"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_short(x, depth + 1)}" for k, x in list(v.items())[:4]) + "}"
    if dataclasses.is_dataclass(v):
        fields = [f for f in dataclasses.fields(v) if f.repr]
        return f"{type(v).__name__}(" + ", ".join(
            f"{f.name}={_short(getattr(v, f.name), depth + 1)}" for f in fields) + ")"
    return type(v).__name__


def preorder(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    """Return the nodes under ``root`` in file order (py_trees' iterate() is post-order), less a TreeRoot wrapper."""
    out = [] if getattr(root, "is_tree_root", False) else [root]
    for child in root.children:
        out += preorder(child)
    return out


def node_paths(root: py_trees.behaviour.Behaviour) -> dict[int, str]:
    """Return id(node) -> stable path ('pick/detect_retry/detect') for every node under ``root``."""
    paths: dict[int, str] = {}

    def walk(node: py_trees.behaviour.Behaviour, prefix: str) -> None:
        path = f"{prefix}/{node.name}" if prefix else node.name
        paths[id(node)] = path
        for child in node.children:
            walk(child, path)

    # A TreeRoot wrapper is not part of node paths (as in Failure.node): start at its child.
    for top in root.children if getattr(root, "is_tree_root", False) else [root]:
        walk(top, "")
    return paths


# --------------------------------------------------------------------------- the start record's run options

TRACE_FORMAT = 2
"""Version of the record schema (docs/trace-format.md): 2 added the run options and calls' ``node``."""


def run_options(tree: Any, root: Any, *, backend: str, params: dict[str, Any], scene: str | None,
                inject: str | None, max_sim_time: float, search_path: Sequence[str | Path],
                inputs: Mapping[str, Any] | None, realtime: bool, gui: bool) -> dict[str, Any]:
    """Return the start record's fields that let ``frida-bt replay`` run the same run again.

    ``tree`` is what the caller passed to :func:`frida_bt.runtime.run` (a file, or a loaded tree: then
    ``tree_file`` is None and the run cannot be replayed); ``root`` the loaded tree.  ``tree_files``
    hashes the tree file and every file it includes (paths relative to the tree file's directory), so
    a replay can tell that the tree it would load is not the one that ran.
    """
    top = Path(tree).resolve() if isinstance(tree, (str, Path)) else None
    # a scene given as a file: absolute, so a replay from another directory finds it, and hashed like the tree
    scene_file = Path(scene).resolve() if scene and Path(scene).suffix in (".yaml", ".yml") and Path(scene).is_file() \
        else None
    return {
        "trace_format": TRACE_FORMAT, "tree_file": str(top) if top else None,
        "tree_files": _tree_files(top, getattr(root, "spec", None)) if top else {},
        "params": params, "scene": str(scene_file) if scene_file else scene,
        "scene_sha256": file_sha256(scene_file) if scene_file else None, "inject": inject, "max_sim_time": max_sim_time,
        "search_path": [str(Path(d).resolve()) for d in search_path],
        "inputs": sorted(inputs) if inputs else [], "realtime": realtime, "gui": gui, "backend": backend,
    }


def file_sha256(path: Path) -> str:
    """Return the hex sha256 of a file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree_files(top: Path, spec: Any) -> dict[str, str]:
    """Hash the tree file and the files its nodes came from (its includes), by path relative to its directory."""
    files = {top}
    stack = [getattr(spec, "root", None)]
    while stack:
        node = stack.pop()
        if node is None:
            continue
        mark = getattr(node, "mark", None)
        if mark is not None and getattr(mark, "file", ""):
            files.add(Path(mark.file).resolve())
        stack.extend(getattr(node, "children", ()))
    return {os.path.relpath(f, top.parent): file_sha256(f) for f in sorted(files) if f.is_file()}


# --------------------------------------------------------------------------- backend calls


class _TappedJob:
    """A Job that reports when it ends, passing everything else through."""

    def __init__(self, job: Any, backend: str, method: str, trace: Trace, started: dict[str, Any],
                 args: tuple[Any, ...] = ()) -> None:
        self._job, self._backend, self._method, self._trace, self.args = job, backend, method, trace, args
        self._started = started  # the call record that made this job: its node is the job's node
        self.name = job.name
        self._ended = False

    def poll(self) -> Any:
        t0 = time.perf_counter()
        status = self._job.poll()
        if not self._ended and status.value != "RUNNING":
            self._ended = True
            failure = self._job.failure
            outcome = status.value + (f" {failure.code}" if failure is not None else "")
            self._end(outcome, time.perf_counter() - t0)
        return status

    def _end(self, outcome: str, seconds: float) -> None:
        self._trace.call(self._backend, self._method, None, outcome, seconds, started=self._started)
        for observer in self._trace.observers:
            observer.job_ended(self._backend, self._method, self.args, self._job)

    def result(self) -> Any:
        return self._job.result()

    @property
    def failure(self) -> Any:
        return self._job.failure

    def cancel(self) -> None:
        self._job.cancel()
        if not self._ended:
            self._ended = True
            self._end("CANCELED", 0.0)


class _Tapped:
    """A backend whose method calls are recorded into a trace."""

    def __init__(self, name: str, target: Any, trace: Trace) -> None:
        self._name, self._target, self._trace = name, target, trace

    def __getattr__(self, attr: str) -> Any:
        value = getattr(self._target, attr)
        if attr.startswith("_") or not callable(value):
            return value

        def call(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            summary = ", ".join([summarize(a, 60) for a in args] + [f"{k}={summarize(v, 60)}" for k, v in kwargs.items()])
            try:
                out = value(*args, **kwargs)
            except Exception as e:
                self._trace.call(self._name, attr, summary, f"raised {type(e).__name__}: {e}", time.perf_counter() - t0)
                raise
            is_job = hasattr(out, "poll") and hasattr(out, "cancel") and hasattr(out, "result")
            outcome = "job" if is_job else summarize(out, 60)
            rec = self._trace.call(self._name, attr, summary, outcome, time.perf_counter() - t0)
            if not is_job:
                return out
            for observer in self._trace.observers:
                observer.job_started(self._name, attr, args)
            return _TappedJob(out, self._name, attr, self._trace, rec, args)

        return call


# --------------------------------------------------------------------------- the trace


class _StatusVisitor(py_trees.visitors.VisitorBase):
    """Collect (node, status) as each node is ticked, and tell ``on_node`` which node just ticked."""

    def __init__(self, on_node: Any) -> None:
        super().__init__(full=False)
        self.seen: list[py_trees.behaviour.Behaviour] = []
        self._on_node = on_node

    def initialise(self) -> None:
        self.seen = []

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        self.seen.append(behaviour)
        self._on_node(behaviour)


class Trace:
    """Collects one record per tick; writes JSONL to ``sink`` (a path, an open file, or None = memory only).

    Args:
        sink: where to write lines as they happen.
        timings: include wall milliseconds of backend calls; False for deterministic snapshot traces.
    """

    def __init__(self, sink: str | Path | IO[str] | None = None, *, timings: bool = True) -> None:
        self.timings = timings
        self.records: list[dict[str, Any]] = []
        self._own_file = isinstance(sink, (str, Path))
        self._file: IO[str] | None = open(sink, "w") if self._own_file else sink  # noqa: SIM115 - closed in close()
        self._calls: list[dict[str, Any]] = []
        self._unowned: list[dict[str, Any]] = []  # calls made since the last node was visited
        self._visitor = _StatusVisitor(self._own_calls)
        self._paths: dict[int, str] = {}
        self._last: dict[int, tuple[str, str]] = {}
        self._nodes: list[py_trees.behaviour.Behaviour] = []
        self._namespace = ""
        self._stream_was_on = False
        self.observers: list[Any] = []
        """Told of jobs, blackboard values and ticks as they happen (frida_bt.scene_recording)."""

    # ------------------------------------------------------------------ wiring
    def wrap_backends(self, kwargs: dict[str, Any]) -> dict[str, Any]:
        """Return setup kwargs whose task backends record their calls here."""
        return {k: (_Tapped(k, v, self) if k in TASK_BACKENDS and v is not None else v) for k, v in kwargs.items()}

    def attach(self, tree: py_trees.trees.BehaviourTree, root: py_trees.behaviour.Behaviour, namespace: str) -> None:
        """Watch ``tree`` ticking; ``root`` is the frida tree inside it (paths start at its name)."""
        tree.add_visitor(self._visitor)
        self._paths = node_paths(root)
        self._nodes = preorder(root)
        self._namespace = namespace.rstrip("/") + "/"
        self._stream_was_on = py_trees.blackboard.Blackboard.activity_stream is not None
        py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=100_000)

    def call(self, backend: str, method: str, args: str | None, outcome: str, seconds: float,
             started: dict[str, Any] | None = None) -> dict[str, Any]:
        """Record one backend call (or, when ``args`` is None, the end of the job that call ``started`` made).

        A call's ``node`` is the node that made it: a node ticks (and calls) before the tree yields it to
        the visitors, so the calls made since the previous node was visited are its own.  A job's end
        belongs to the node that started the job, even when another node cancels it (a guard stopping
        its child).  Calls made outside a tick (the runtime's ``motion.stop()``) have no node.
        """
        rec: dict[str, Any] = {"backend": backend, "method": method}
        if args is not None:
            rec["args"] = args
        rec["outcome"] = outcome
        if self.timings:
            rec["ms"] = round(seconds * 1e3, 3)
        self._calls.append(rec)
        if started is not None and "node" in started:
            rec["node"] = started["node"]
        else:
            self._unowned.append(rec)
        return rec

    def _own_calls(self, node: py_trees.behaviour.Behaviour) -> None:
        path = self._paths.get(id(node))
        if path is None or not self._unowned:
            return
        for rec in self._unowned:
            rec["node"] = path
        self._unowned = []

    # ------------------------------------------------------------------ records
    def begin(self, **header: Any) -> None:
        """Write the ``start`` record: the header fields and the tree's nodes in order."""
        from frida_bt.behaviours.conditions import Choice

        # A branch choice's FAILURE is an answer ("no"), not a fault: readers of the trace tell them apart.
        nodes = [{"path": self._paths[id(n)], "type": type(n).__name__, **({"choice": True} if isinstance(n, Choice)
                                                                         else {})} for n in self._nodes]
        self._write({"kind": "start", **header, "nodes": nodes})
        for observer in self.observers:
            observer.begin(nodes)

    def tick(self, tick: int, sim_time: float) -> dict[str, Any]:
        """Write the record of the tick that just ran (``sim_time`` at its start, seconds)."""
        rec: dict[str, Any] = {"kind": "tick", "tick": tick, "t": round(sim_time, 6)}
        status, feedback = self._changes()
        for name, part in (("status", status), ("feedback", feedback), ("bb", self._bb_writes()),
                           ("calls", self._drain_calls())):
            if part:
                rec[name] = part
        self._write(rec)
        for observer in self.observers:
            observer.tick(rec)
        return rec

    def end(self, **result: Any) -> None:
        """Write the ``end`` record (the result and any calls made while stopping)."""
        rec: dict[str, Any] = {"kind": "end", **result}
        status, _ = self._changes(scan_only=True)
        if status:
            rec["status_changes"] = status
        if calls := self._drain_calls():
            rec["calls"] = calls
        self._write(rec)
        for observer in self.observers:
            observer.end(self.records)

    def close(self) -> None:
        """Stop the activity stream (unless it was on before) and close an owned file."""
        if not self._stream_was_on:
            py_trees.blackboard.Blackboard.disable_activity_stream()
        if self._own_file and self._file is not None:
            self._file.close()
            self._file = None

    def _changes(self, scan_only: bool = False) -> tuple[dict[str, str], dict[str, str]]:
        status: dict[str, str] = {}
        feedback: dict[str, str] = {}
        seen = [] if scan_only else self._visitor.seen
        visited = {id(n) for n in seen}
        for node in seen:
            self._note(node, status, feedback, ticked=True)
        for node in self._nodes:  # stopped without a tick: went INVALID under its parent's stop()
            if id(node) not in visited and self._last.get(id(node), ("INVALID", ""))[0] != node.status.value:
                self._note(node, status, feedback, ticked=False)
        self._visitor.seen = []
        return status, feedback

    def _note(self, node: py_trees.behaviour.Behaviour, status: dict[str, str], feedback: dict[str, str],
              ticked: bool) -> None:
        path = self._paths.get(id(node))
        if path is None:
            return
        old_status, old_fb = self._last.get(id(node), ("INVALID", ""))
        new = (node.status.value, node.feedback_message or "")
        # A ticked node that ends (SUCCESS/FAILURE) ran a fresh activation: record it even when it
        # ends as it did last time (a retry's second failed attempt); RUNNING only when it starts.
        if new[0] != old_status or (ticked and new[0] in ("SUCCESS", "FAILURE")):
            status[path] = new[0]
        if new[1] != old_fb and new[1]:
            feedback[path] = new[1]
        self._last[id(node)] = new

    def _bb_writes(self) -> list[dict[str, str]]:
        stream = py_trees.blackboard.Blackboard.activity_stream
        if stream is None:
            return []
        kinds = (py_trees.blackboard.ActivityType.WRITE.value, py_trees.blackboard.ActivityType.INITIALISED.value)
        out = []
        for item in stream.data:
            if item.activity_type in kinds:
                key = item.key[len(self._namespace):] if item.key.startswith(self._namespace) else item.key
                out.append({"key": key, "value": summarize(item.current_value)})
                for observer in self.observers:
                    observer.value_written(key, item.current_value)
        stream.clear()
        return out

    def _drain_calls(self) -> list[dict[str, Any]]:
        calls, self._calls = self._calls, []
        self._unowned = []
        return calls

    def _write(self, rec: dict[str, Any]) -> None:
        self.records.append(rec)
        if self._file is not None:
            self._file.write(json.dumps(rec, sort_keys=False) + "\n")
            self._file.flush()

__all__ = ["Trace", "dump_text", "node_paths", "preorder", "read_trace", "render_timeline", "summarize"]
