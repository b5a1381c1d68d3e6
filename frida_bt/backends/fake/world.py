"""The fake world: a few boxes on a table, the arm's commanded pose, what the gripper holds.

Just enough state that postconditions agree with actions: closing at an
object reports contact and holds it, a held object moves with the gripper,
opening drops it onto the surface below, and a re-detection sees it there.
It is a bookkeeping model, not physics.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

from frida_bt.backends.fake.script import Outcome, Script
from frida_bt.backends.jobs import JobBase
from frida_bt.clock import SimClock
from frida_bt.constants import NAMED_POSES
from frida_bt.errors import BackendError, UsageError
from frida_bt.types import Code, FailureKind, Pose, Vec3

TABLE_Z = 0.0
"""Table top height in link_base, metres (the sim's table too)."""

KIND_OF_CODE = {
    Code.OBJECT_NOT_FOUND: FailureKind.PERCEPTION, Code.OUT_OF_REACH: FailureKind.PERCEPTION,
    Code.NO_CLUSTER: FailureKind.PERCEPTION, Code.NO_PLANE: FailureKind.PERCEPTION,
    Code.NOT_ELONGATED: FailureKind.PERCEPTION, Code.NO_GRASP: FailureKind.PLANNING,
    Code.NO_PLACE_POINT: FailureKind.PLANNING, Code.IK_FAILED: FailureKind.PLANNING,
    Code.PLAN_FAILED: FailureKind.PLANNING, Code.CARTESIAN_INCOMPLETE: FailureKind.PLANNING,
    Code.COLLISION: FailureKind.PLANNING, Code.TIMEOUT: FailureKind.TIMEOUT, Code.CANCELED: FailureKind.CANCELED,
}
"""The failure kind a scripted ``fail:CODE`` gets; unlisted codes are EXECUTION."""

MISS_CODE = {
    "detect": Code.OBJECT_NOT_FOUND, "pick_cloud": Code.NO_CLUSTER, "place_cloud": Code.NO_PLANE,
    "flat_grasp": Code.OBJECT_NOT_FOUND, "rim_grasp": Code.OBJECT_NOT_FOUND, "grasps": Code.NO_GRASP,
    "place_points": Code.NO_PLACE_POINT, "move_to_pose": Code.IK_FAILED, "move_joints": Code.PLAN_FAILED,
    "guarded_descent": Code.NO_CONTACT,
}
"""What 'miss' means for each call; calls not listed fail with BACKEND_ERROR."""


LOW_BODY = 0.04
"""A body at most this high and wider than the hand is a slab, held by a step of it ``LOW_STEP`` wide, metres."""
LOW_STEP = 0.03


@dataclass(frozen=True)
class FakeObject:
    """A box-shaped object: centroid and full size (x, y, z), metres."""

    label: str
    centroid: Vec3
    size: Vec3

    @property
    def top(self) -> float:
        """Height of its top face, metres."""
        return self.centroid[2] + self.size[2] / 2

    def grip_width(self, opening: float) -> float:
        """The width closed fingers report: its narrower side, or a step of a slab wider than ``opening``."""
        width = min(self.size[:2])
        if width > opening and self.size[2] <= LOW_BODY:
            return LOW_STEP
        return min(width, opening)


def _on_table(label: str, x: float, y: float, size: Vec3) -> FakeObject:
    return FakeObject(label, (x, y, TABLE_Z + size[2] / 2), size)


DEFAULT_OBJECTS = (
    _on_table("bottle", 0.00, -0.45, (0.065, 0.065, 0.20)),
    _on_table("can", 0.15, -0.40, (0.066, 0.066, 0.12)),
    _on_table("cup", -0.15, -0.40, (0.08, 0.08, 0.10)),
    _on_table("mug", -0.25, -0.50, (0.08, 0.08, 0.10)),
    _on_table("bowl", 0.00, -0.62, (0.16, 0.16, 0.07)),
    _on_table("fork", 0.12, -0.55, (0.19, 0.025, 0.01)),
    _on_table("knife", 0.20, -0.60, (0.21, 0.02, 0.01)),
    _on_table("spoon", -0.12, -0.58, (0.17, 0.035, 0.012)),
    _on_table("plate", -0.30, -0.35, (0.22, 0.22, 0.02)),
)
"""The default fake scene: the seed's object library on a table along -y of link_base."""


def objects_from(spec: Mapping[str, Any] | None) -> dict[str, FakeObject]:
    """Return the scene's objects: the defaults, or ``{label: {xy: [x, y], size: [sx, sy, sz]}}``."""
    if spec is None:
        return {o.label: o for o in DEFAULT_OBJECTS}
    out = {}
    for label, fields in spec.items():
        try:
            sx, sy, sz = (float(v) for v in fields.get("size", (0.06, 0.06, 0.12)))
            x, y = (float(v) for v in fields["xy"])
        except (KeyError, TypeError, ValueError) as e:
            raise UsageError(f"fake script: object '{label}' needs xy: [x, y] and optional size: [sx, sy, sz]") from e
        out[label] = _on_table(label, x, y, (sx, sy, sz))
    return out


class FakeJob(JobBase[Any]):
    """Stays RUNNING until ``latency`` sim seconds have passed, then applies ``effect`` and succeeds."""

    def __init__(self, name: str, clock: SimClock, latency: float, effect: Callable[[], Any]) -> None:
        super().__init__(name)
        self._clock, self._due, self._effect = clock, clock.now() + latency, effect

    def _advance(self) -> None:
        if self._clock.now() >= self._due - 1e-9:
            self._succeed(self._effect())


class FakeWorld:
    """The shared state of the fake backends, and the job factory that applies the script."""

    def __init__(self, script: Script, clock: SimClock, objects: Mapping[str, FakeObject]) -> None:
        self.script, self.clock = script, clock
        self.objects: dict[str, FakeObject] = dict(objects)
        self.joints: tuple[float, ...] = NAMED_POSES["nav_pose"]
        self.tcp: Pose | None = None
        """Commanded gripper_grasp_frame pose; None after a joint move (the fake has no FK)."""
        self.held: str | None = None
        self.hold_offset: Vec3 = (0.0, 0.0, 0.0)
        self.scene: set[str] = set()
        self.attached: set[str] = set()
        self.calls: list[str] = []
        """Every call made, in order (for tests)."""

    def job(self, call: str, effect: Callable[[Outcome], Any]) -> FakeJob:
        """Return the Job of one ``call``: its scripted outcome decides success, failure or a raise."""
        self.calls.append(call)
        outcome = self.script.next(call)
        if outcome.kind == "raise":
            raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"fake {call}: scripted exception")
        latency = float("inf") if outcome.kind == "hang" else float(outcome.latency or 0.0)

        def run() -> Any:
            if outcome.kind == "fail":
                raise BackendError(KIND_OF_CODE.get(outcome.code, FailureKind.EXECUTION), outcome.code,
                                   f"fake {call}: scripted {outcome.code}")
            if outcome.kind == "miss":
                code = MISS_CODE.get(call, Code.BACKEND_ERROR)
                raise BackendError(KIND_OF_CODE.get(code, FailureKind.EXECUTION), code, f"fake {call}: scripted miss")
            return effect(outcome)

        return FakeJob(call, self.clock, latency, run)

    # ------------------------------------------------------------------ world queries and updates
    def find(self, label: str) -> FakeObject:
        """Return the object called ``label``; OBJECT_NOT_FOUND when there is none."""
        if label not in self.objects:
            raise BackendError(FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND, f"no '{label}' in view")
        return self.objects[label]

    def nearest(self, xyz: Vec3, within: float) -> FakeObject | None:
        """Return the object whose box, grown by ``within``, contains ``xyz``, nearest first."""
        hits = []
        for o in self.objects.values():
            d = [abs(xyz[i] - o.centroid[i]) - o.size[i] / 2 for i in range(3)]
            if all(v <= within for v in d):
                hits.append((sum(max(v, 0.0) ** 2 for v in d), o.label))
        return self.objects[min(hits)[1]] if hits else None

    def surface_below(self, x: float, y: float, exclude: str | None = None) -> float:
        """Return the height of the highest surface under (x, y): an object's top or the table."""
        skip = {self.held, exclude}
        tops = [o.top for o in self.objects.values() if o.label not in skip
                and abs(x - o.centroid[0]) <= o.size[0] / 2 and abs(y - o.centroid[1]) <= o.size[1] / 2]
        return max(tops, default=TABLE_Z)

    def move_tcp(self, pose: Pose | None) -> None:
        """Record a new commanded TCP pose; a held object moves with it."""
        self.tcp = pose
        if self.held is not None and pose is not None:
            (x, y, z), (dx, dy, dz) = pose.position, self.hold_offset
            self.objects[self.held] = replace(self.objects[self.held], centroid=(x + dx, y + dy, z + dz))

    def grab(self, label: str) -> None:
        """Hold ``label`` at its current offset from the TCP."""
        assert self.tcp is not None
        self.held = label
        o = self.objects[label]
        (x, y, z), (tx, ty, tz) = o.centroid, self.tcp.position
        self.hold_offset = (x - tx, y - ty, z - tz)

    def release(self) -> None:
        """Drop the held object onto the surface under it."""
        if self.held is None:
            return
        o = self.objects[self.held]
        self.held = None
        z = self.surface_below(o.centroid[0], o.centroid[1], exclude=o.label) + o.size[2] / 2
        self.objects[o.label] = replace(o, centroid=(o.centroid[0], o.centroid[1], z))
