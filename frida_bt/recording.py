"""Recordings of a run: what RViz showed FRIDA's developers, without ROS.

The runtime gives the leaves a ``recorder`` (setup kwarg) and logs the tree's
status into it over sim time; with a :class:`RerunRecorder`, the scene - what
the backends computed and the world's ground truth - is logged from the
outside by :mod:`frida_bt.scene_recording`.  :class:`NullRecorder` is the
default and costs nothing; :class:`RerunRecorder` writes a rerun ``.rrd``
file (rerun-sdk is imported only when one is made).  Entity paths are
slash-separated (``world/perception/cluster``, ``tree/pick/detect``: all of
them in docs/recording.md); time is the run's sim time on the ``sim``
timeline.  :func:`read_recording` reads a file back with rerun's own reader.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

STATUS_VALUES = {"INVALID": 0.0, "RUNNING": 1.0, "SUCCESS": 2.0, "FAILURE": -1.0}
"""Node status as a number, so a node's status plots as a step line over time."""

MAX_POINTS = 20_000
"""Clouds are thinned to at most this many points: 77k coloured points cost ~0.6 MB a frame."""


class Recorder(Protocol):
    """Where backends and the runtime log what they see and do."""

    def set_time(self, sim_time_s: float) -> None:
        """Stamp what follows with sim time, seconds."""
        ...

    def log_status(self, node_path: str, status: str) -> None:
        """Log a tree node's new status ('RUNNING', 'SUCCESS', 'FAILURE', 'INVALID')."""
        ...

    def log_points(self, entity: str, points: Any, colors: Any = None, radius: float = 0.003) -> None:
        """Log an (N, 3) cloud in link_base, metres; ``colors`` (N, 3) uint8 or None."""
        ...

    def log_boxes(self, entity: str, centers: Any, half_sizes: Any, labels: Sequence[str] | None = None) -> None:
        """Log axis-aligned boxes: (N, 3) centres and half sizes, metres."""
        ...

    def log_trajectory(self, entity: str, points: Any) -> None:
        """Log a path as a line strip: (N, 3) positions in link_base, metres (e.g. the TCP path)."""
        ...

    def log_text(self, entity: str, text: str, level: str = "INFO") -> None:
        """Log a line of text."""
        ...

    def close(self) -> None:
        """Flush and close; idempotent."""
        ...


class NullRecorder:
    """A recorder that records nothing (the default)."""

    def set_time(self, sim_time_s: float) -> None:
        """Ignore the time."""

    def log_status(self, node_path: str, status: str) -> None:
        """Ignore the status."""

    def log_points(self, entity: str, points: Any, colors: Any = None, radius: float = 0.003) -> None:
        """Ignore the points."""

    def log_boxes(self, entity: str, centers: Any, half_sizes: Any, labels: Sequence[str] | None = None) -> None:
        """Ignore the boxes."""

    def log_trajectory(self, entity: str, points: Any) -> None:
        """Ignore the path."""

    def log_text(self, entity: str, text: str, level: str = "INFO") -> None:
        """Ignore the text."""

    def close(self) -> None:
        """Nothing to close."""


class RerunRecorder:
    """Write a rerun recording to an ``.rrd`` file (no viewer needed; open it with ``rerun FILE``)."""

    def __init__(self, path: str | Path, application_id: str = "frida_bt", recording_id: str | None = None) -> None:
        """Open ``path`` for writing; ``recording_id`` defaults to the file's stem so reruns are stable."""
        import rerun as rr

        self._rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = rr.RecordingStream(application_id, recording_id=recording_id or self.path.stem)
        self._stream.set_sinks(rr.FileSink(str(self.path)))
        self._closed = False
        self.now = 0.0
        """The sim time last set, seconds."""

    @property
    def stream(self) -> Any:
        """The rerun RecordingStream (for loggers of richer entities: frida_bt.scene_recording)."""
        return self._stream

    def set_time(self, sim_time_s: float) -> None:
        """Stamp what follows on the ``sim`` timeline."""
        self.now = float(sim_time_s)
        self._stream.set_time("sim", duration=self.now)

    def log_status(self, node_path: str, status: str) -> None:
        """Log the status as a step value under ``tree/<path>`` and as a text line."""
        rr = self._rr
        self._stream.log(f"tree/{node_path}", rr.Scalars(STATUS_VALUES.get(status, 0.0)))
        self._stream.log("tree/log", rr.TextLog(f"{node_path}: {status}", level=_level(status)))

    def log_points(self, entity: str, points: Any, colors: Any = None, radius: float = 0.003) -> None:
        """Log a cloud, thinned by a fixed stride to at most MAX_POINTS."""
        import numpy as np

        pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
        stride = max(1, -(-len(pts) // MAX_POINTS))
        cols = None if colors is None else np.asarray(colors)[::stride]
        self._stream.log(entity, self._rr.Points3D(pts[::stride], colors=cols, radii=radius))

    def log_boxes(self, entity: str, centers: Any, half_sizes: Any, labels: Sequence[str] | None = None) -> None:
        """Log boxes by centre and half size."""
        self._stream.log(entity, self._rr.Boxes3D(centers=centers, half_sizes=half_sizes,
                                                  labels=list(labels) if labels is not None else None))

    def log_trajectory(self, entity: str, points: Any) -> None:
        """Log a path as one line strip."""
        import numpy as np

        strip = np.asarray(points, dtype=np.float32).reshape(-1, 3)
        self._stream.log(entity, self._rr.LineStrips3D([strip]))

    def log_text(self, entity: str, text: str, level: str = "INFO") -> None:
        """Log a text line."""
        self._stream.log(entity, self._rr.TextLog(text, level=level))

    def close(self) -> None:
        """Flush the file sink and disconnect."""
        if self._closed:
            return
        self._closed = True
        self._stream.flush()
        self._stream.disconnect()


def _level(status: str) -> str:
    return {"FAILURE": "WARN", "SUCCESS": "INFO"}.get(status, "DEBUG")


_INDEX_COLUMNS = {"rerun.controls.RowId", "log_time", "log_tick", "sim"}


def read_recording(path: str | Path) -> dict[str, list[tuple[float | None, dict[str, Any]]]]:
    """Read an ``.rrd`` back with rerun's own reader: entity path -> [(sim time s or None if static, components)].

    Components are keyed as rerun names them (``Points3D:positions``, ``Transform3D:translation``,
    a bare name for ``AnyValues``);
    each value is that row's list of instances.  Rows come sorted by time, static rows first.
    """
    from rerun.chunk import RrdReader

    out: dict[str, list[tuple[float | None, dict[str, Any]]]] = {}
    for chunk in RrdReader(str(path)).stream().to_chunks():
        batch = chunk.to_record_batch()
        names = batch.schema.names
        times = batch.column("sim").cast("int64").to_pylist() if "sim" in names else [None] * batch.num_rows
        columns = {n: batch.column(n).to_pylist() for n in names if n not in _INDEX_COLUMNS}
        rows = out.setdefault(chunk.entity_path, [])
        for i, t in enumerate(times):
            rows.append((None if t is None else t * 1e-9, {n: c[i] for n, c in columns.items() if c[i] is not None}))
    for rows in out.values():
        rows.sort(key=lambda row: -1.0 if row[0] is None else row[0])
    return out


def value_at(rows: list[tuple[float | None, dict[str, Any]]], t: float, component: str) -> Any:
    """The value of ``component`` in effect at sim time ``t`` in ``read_recording`` rows (the latest row at or
    before ``t``, static rows included), or None."""
    value = None
    for when, comps in rows:
        if (when is None or when <= t + 1e-9) and component in comps:
            value = comps[component]
    return value
