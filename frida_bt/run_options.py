"""How to run a tree: the one options object of ``frida-bt run`` and :func:`frida_bt.runtime.run`.

The CLI turns its flags into a :class:`RunOptions`; ``run(tree, params, options)``
takes it (or the same fields as keyword arguments) and hands the bundle's part
to :func:`frida_bt.backends.make_backends` as a :class:`BackendOptions`, so no
option is passed on by hand from one function to the next.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from frida_bt.backends.bundle import BackendOptions
from frida_bt.clock import Clock
from frida_bt.errors import UsageError
from frida_bt.recording import Recorder

MAX_SIM_TIME = 600.0
"""Default limit on a run's clock time, seconds; the run fails with TIMEOUT past it."""

HOLD, SAFE_POSE = "hold", "safe_pose"
"""What a canceled run does (``after_cancel``): stop the arm where it is at once, or let the
tree's own failure handling take it to its safe pose (within ``runtime.SAFE_STOP_S``), as at the time limit."""

Cancel = threading.Event | Callable[[], bool] | None


@dataclasses.dataclass(frozen=True)
class RunOptions:
    """Everything about one run but the tree and its params.

    ``backends`` names a bundle the run builds (and closes) or is a ready one (a
    :class:`~frida_bt.backends.bundle.Backends` or a dict of setup kwargs) that stays the caller's.
    """

    backends: str | Mapping[str, Any] = "sim"
    """A bundle name ('sim', 'fake', 'ros2', a plugin's) or ready backends."""
    seed: int = 0
    """Seeds the backends' rng and the scene."""
    scene: str | None = None
    """The sim scene name or file."""
    gui: bool = False
    """Open the physics window (sim)."""
    inject: str | None = None
    """A failure-injection script (the fake script grammar; on the sim in front of the real calls)."""
    backend_options: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """The bundle's own options (``BackendOptions.extra``), e.g. the ros2 bundle's ``wait``."""
    clock: Clock | None = None
    """The run's clock; default the bundle's, else a fresh SimClock."""
    cancel: Cancel = None
    """A threading.Event or a callable; when set or true the run stops with CANCELED."""
    after_cancel: str = HOLD
    """``'hold'``: a cancel stops the arm where it is at the next tick; ``'safe_pose'``: the running
    calls fail and the tree's failure handling takes the arm to its safe pose first."""
    inputs: Mapping[str, Any] | None = None
    """Blackboard values the tree declares as ``inputs``."""
    max_sim_time: float = MAX_SIM_TIME
    """Limit on clock time, seconds; past it the run fails with TIMEOUT."""
    trace: Any = None
    """A JSONL path or a :class:`frida_bt.trace.Trace` to record every tick into."""
    record: str | Path | Recorder | None = None
    """An ``.rrd`` path or a Recorder; the tree's status (and with rerun, the scene) over sim time."""
    realtime: bool = False
    """Pace sim time to the wall clock (for watching with ``gui``)."""
    search_path: Sequence[str | Path] = ()
    """Extra include directories."""
    on_tick: Callable[[Any], None] | None = None
    """Called after every tick with a :class:`frida_bt.runtime.TickView`."""

    def __post_init__(self) -> None:
        if self.after_cancel not in (HOLD, SAFE_POSE):
            raise UsageError(f"after_cancel must be '{HOLD}' or '{SAFE_POSE}', got {self.after_cancel!r}")

    @classmethod
    def of(cls, options: RunOptions | None = None, /, **fields: Any) -> RunOptions:
        """Return ``options`` (default all defaults) with ``fields`` by name; an unknown name is a UsageError."""
        unknown = sorted(set(fields) - _FIELDS)
        if unknown:
            raise UsageError(f"run(): unknown option(s) {', '.join(unknown)}; known: {', '.join(sorted(_FIELDS))}")
        return dataclasses.replace(options or cls(), **fields)

    @property
    def owns_backends(self) -> bool:
        """Whether the run builds its backends (a bundle name), and so closes them when it ends."""
        return isinstance(self.backends, str)

    def backend_name(self) -> str:
        """The bundle's name, or ``'custom'`` for ready backends (as the trace's start record says)."""
        return self.backends if isinstance(self.backends, str) else "custom"

    def for_backends(self, recorder: Recorder | None) -> BackendOptions:
        """The bundle's part of these options, with the run's ``recorder``."""
        return BackendOptions(seed=self.seed, scene=self.scene, gui=self.gui, inject=self.inject,
                              recorder=recorder, extra=dict(self.backend_options))


_FIELDS = frozenset(f.name for f in dataclasses.fields(RunOptions))

__all__ = ["HOLD", "MAX_SIM_TIME", "SAFE_POSE", "Cancel", "RunOptions"]
