"""The result of a run and its JSON form (DESIGN §7: what ``run --json`` writes)."""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field
from typing import Any

from frida_bt.types import Failure

CANCELED = "CANCELED"
"""The status of a run stopped from outside before the tree ended."""

EXIT_CANCELED = 130
"""Exit code of a canceled run: 128 + SIGINT, what a shell reports for a process ended by Ctrl-C."""


@dataclass(frozen=True)
class RunResult:
    """What a run ended with.

    Attributes:
        status: 'SUCCESS', 'FAILURE', or 'CANCELED' (the run was stopped from outside: Ctrl-C, SIGTERM, ``cancel``).
        failure: why it failed (kind, code, message, node), None on success.
        outputs: the tree's declared outputs by key, as values (e.g. ``pick_result``).
        ticks: how many times the tree was ticked.
        sim_time_s: clock time the run took, seconds (sim time with the sim or fakes).
        wall_time_s: wall time of the tick loop, seconds.
        phases: wall milliseconds per top-level phase (see :mod:`frida_bt.runtime`).
        seed: the seed the backends were built with.
        oracle: ground-truth evaluation from the world, None without one.
        failures: every failure recorded in the run, in order, each with ``recovered`` (a node above it
            later succeeded); ``failure`` is the first one not recovered (see :mod:`frida_bt.failures`).
        robot_state: where the run left the robot (``joints``, ``at_pose``: the named pose it is at or None,
            ``nearest_pose`` and its error, ``gripper``: width, contact, closed), None without a motion backend.
    """

    status: str
    failure: Failure | None
    outputs: dict[str, Any] = field(default_factory=dict)
    ticks: int = 0
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    phases: dict[str, float] = field(default_factory=dict)
    seed: int = 0
    oracle: dict[str, Any] | None = None
    robot_state: dict[str, Any] | None = None
    failures: tuple[Any, ...] = ()

    @property
    def ok(self) -> bool:
        """Whether the task succeeded."""
        return self.status == "SUCCESS"

    @property
    def exit_code(self) -> int:
        """The CLI's exit code: 0 success, 1 the task failed, 130 canceled (128 + SIGINT, the shell's convention)."""
        if self.status == CANCELED:
            return EXIT_CANCELED
        return 0 if self.ok else 1

    def to_json(self, *, timings: bool = True) -> dict[str, Any]:
        """Return the JSON object of ``run --json``; ``timings=False`` drops wall times (for snapshots)."""
        out: dict[str, Any] = {
            "status": self.status,
            "failure": self.failure.as_dict() if self.failure is not None else None,
            "outputs": {k: jsonable(v) for k, v in self.outputs.items()},
            "ticks": self.ticks,
            "sim_time_s": round(self.sim_time_s, 6),
        }
        if timings:
            out["wall_time_s"] = round(self.wall_time_s, 6)
            out["phases"] = {k: round(v, 3) for k, v in self.phases.items()}
        out["seed"] = self.seed
        out["oracle"] = jsonable(self.oracle) if self.oracle is not None else None
        out["robot_state"] = jsonable(self.robot_state)
        out["failures"] = [{**r.failure.as_dict(), "recovered": r.recovered} for r in self.failures]
        return out


def jsonable(value: Any) -> Any:
    """Convert a value (dataclasses, tuples, enums, numpy) to plain JSON data.

    Arrays become lists; a large array (over 64 items) becomes its shape, since
    run results carry poses and scores, not clouds.
    """
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, enum.Enum):
        return value.value
    if hasattr(value, "tolist") and hasattr(value, "shape"):
        return value.tolist() if getattr(value, "size", 0) <= 64 else {"shape": list(value.shape)}
    if hasattr(value, "item") and hasattr(value, "dtype"):  # numpy scalar
        return jsonable(value.item())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in value]
    return repr(value)
