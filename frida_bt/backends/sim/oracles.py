"""Oracles: ground-truth judgements of a task, never what the tree believes.

:class:`Monitor` watches the physics while the world steps (arm contacts,
how long the target has been held aloft); :func:`evaluate` turns the world's
state into the ``oracle`` dict of ``run --json``:

* ``target``: the object judged - the run's ``object`` param (a label or an
  object's name), else what the tree picked (the world's ``target``), else the
  held object; None when the param names nothing in the scene;
* ``lifted``: the target's bottom is at least SAFETY_HEIGHT above where it rested;
* ``held``: both finger pads touch it now; ``held_for_s``: how long it has been
  held and lifted without a break (a caller asks for a hold period >= 2 s);
* ``rests_on``: 'table' or 'shelf:<level>' where it stands upright, at rest,
  untouched and inside PLACE_MAX_DISTANCE of the arm base, else None;
* ``placed_upright``/``placed_on``/``placed_clear``/``placed_ok``: None when
  nothing was placed (the target was never carried, or is still held);
  otherwise upright at rest on a surface / which one / at least
  PLACE_CLEARANCE from every other object / issue 7's place criterion -
  upright and at rest on the table, clear of every other object, no arm
  collision - and never true for a run that did not succeed;
* ``place_clearance``: the gap in metres between the target's shapes and the
  nearest other object's (None when it is alone);
* ``clean``: the arm and hand touched nothing but the target, and nothing was
  knocked over;
* ``objects``: the same verdict for each object the run's params name (a
  tree that handles several objects, e.g. a pour's container and bowl);
* ``pour_ratio``/``spilled``: particles in the bowl / outside both containers;
* ``arm_collisions``: 'link:other' pairs that touched (the fingers on the
  target or an attached object are grasping, not colliding); ``knocked_over``: objects that started upright and
  now lie tilted by more than 45 deg; ``fell_off``: objects on the floor.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from frida_bt.constants import PLACE_MAX_DISTANCE, SAFETY_HEIGHT

from .geometry import quat_matrix

if TYPE_CHECKING:
    from .world import SimWorld

UPRIGHT_TOLERANCE = math.radians(10.0)
KNOCKED_OVER_TILT = math.radians(45.0)
AT_REST_SPEED = 0.02
"""Linear speed in m/s under which an object counts as at rest."""
SURFACE_TOLERANCE = 0.015
"""Distance in metres between an object's bottom and a surface for it to count as on it."""
PLACE_CLEARANCE = 0.03
"""Least gap in metres a placed object must keep from every other object (issue 7)."""
CLEARANCE_HORIZON = 0.5
"""Objects farther than this (metres) are not measured: the gap is reported as at most this."""


class Monitor:
    """Per-step bookkeeping the oracles need (arm contacts, hold timing, what was carried)."""

    def __init__(self, world: SimWorld) -> None:
        self._world = world
        self.contacts: set[tuple[str, str]] = set()
        """(robot link, other body) pairs that touched; which are grasps is decided when judging."""
        self.finger_links = {world.robot_link_name(i) for i in world.robot.finger_links}
        self.attached_ever: set[str] = set()
        self.carried: set[str] = set()
        """Objects that were held aloft at some time: only these can have been placed."""
        self.held_since: dict[str, float] = {}

    @property
    def arm_collisions(self) -> set[str]:
        """The 'link:other' contacts that are not the fingers on the world's target or an attached object."""
        return set(self.collisions(self._world.target))

    def update(self) -> None:
        """Record this step's contacts and hold state."""
        w = self._world
        names = w.body_names()
        self.attached_ever |= w.attached
        for c in w.p.getContactPoints(bodyA=w.robot.body, physicsClientId=w.client):
            other = names.get(c[2])
            if other is not None and not other.startswith("particle"):
                self.contacts.add((w.robot_link_name(c[3]), other))
        held = {names.get(b) for b in w.gripper.touching()}
        for name in list(self.held_since):
            if name not in held or not lifted(w, name):
                del self.held_since[name]
        for name in held:
            if name in w.objects and lifted(w, name):
                self.held_since.setdefault(name, w.now)
                self.carried.add(name)

    def collisions(self, target: str | None) -> list[str]:
        """Return the 'link:other' contacts, the fingers on ``target`` (or an attached object) excepted."""
        grasped = {target, *self.attached_ever}
        return sorted(f"{link}:{other}" for link, other in self.contacts
                      if not (link in self.finger_links and other in grasped))

    def clean(self, target: str | None) -> bool:
        """Return whether the arm and hand touched nothing but ``target``."""
        return all(other == target for _, other in self.contacts)


def lifted(world: SimWorld, name: str) -> bool:
    """Return whether ``name``'s bottom is at least SAFETY_HEIGHT above its resting height."""
    return lift_height(world, name) >= SAFETY_HEIGHT


def lift_height(world: SimWorld, name: str) -> float:
    """Return how far ``name``'s bottom is above where it rested at the start, metres."""
    return world.objects[name].bottom_z() - world.rest_bottom[name]


def upright(world: SimWorld, name: str, tolerance: float = UPRIGHT_TOLERANCE) -> bool:
    """Return whether ``name``'s z axis is within ``tolerance`` rad of its start orientation's."""
    return _tilt(world, name) <= tolerance


def knocked_over(world: SimWorld) -> list[str]:
    """Return the objects (not spheres, not held) tilted > 45 deg from how they stood at the start."""
    held = {world.body_names().get(b) for b in world.gripper.touching()}
    return sorted(n for n, o in world.objects.items()
                  if o.shape != "sphere" and n not in held and _tilt(world, n) > KNOCKED_OVER_TILT)


def fell_off(world: SimWorld) -> list[str]:
    """Return the objects lying below the table top (dropped to the floor)."""
    return sorted(n for n, o in world.objects.items() if o.bottom_z() < world.table.top_z - 0.1)


def placed_on(world: SimWorld, name: str) -> str | None:
    """Return 'table' or 'shelf:<level>' when ``name`` rests on it, upright, untouched, in reach; else None."""
    obj = world.objects[name]
    lin, _ = obj.velocity()
    touched = any(c[2] == world.robot.body
                  for c in world.p.getContactPoints(bodyA=obj.body_id, physicsClientId=world.client))
    x, y, _ = obj.pose().position
    if lin > AT_REST_SPEED or touched or not upright(world, name) or math.hypot(x, y) > PLACE_MAX_DISTANCE:
        return None
    bottom = obj.bottom_z()
    if world.table.contains(x, y) and abs(bottom - world.table.top_z) < SURFACE_TOLERANCE:
        return "table"
    if world.shelf is not None:
        for i, z in enumerate(world.shelf.levels):
            if abs(bottom - z) < SURFACE_TOLERANCE:
                return f"shelf:{i}"
    return None


def clearance(world: SimWorld, name: str) -> float | None:
    """Return the least distance in metres from ``name``'s shapes to any other object's, None if alone.

    Exact on the convex parts (pybullet's closest points), capped at
    CLEARANCE_HORIZON; 0 when they touch or overlap.  Particles are not objects.
    """
    body = world.objects[name].body_id
    others = [o.body_id for n, o in world.objects.items() if n != name]
    if not others:
        return None
    gap = CLEARANCE_HORIZON
    for other in others:
        for c in world.p.getClosestPoints(body, other, CLEARANCE_HORIZON, physicsClientId=world.client):
            gap = min(gap, max(0.0, float(c[8])))
    return gap


def evaluate(world: SimWorld, monitor: Monitor, target: str | None = None, *, status: str | None = None,
             params: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Return the oracle dict of a run (see the module doc).

    Args:
        target: judge this object (a name or label) and ignore ``params``' choice of it.
        status: the run's status; any but SUCCESS makes ``placed_ok`` false (or None).
        params: the run's params: ``object`` names the target, every param naming an object gets a verdict.
    """
    params = params or {}
    held_now = sorted(n for n in (world.body_names().get(b) for b in world.gripper.touching()) if n in world.objects)
    asked = target if target is not None else params.get(OBJECT_PARAM) or None
    if asked is not None:
        name = resolve(world, str(asked))
    else:
        name = world.target if world.target in world.objects else (held_now[0] if held_now else None)
    shared = {"held_objects": held_now, "knocked_over": knocked_over(world), "fell_off": fell_off(world)}
    out = {**verdict(world, monitor, name, held_now, status, shared["knocked_over"]), **shared}
    named = {str(v): resolve(world, str(v)) for k, v in params.items()
             if isinstance(v, str) and v and (k == OBJECT_PARAM or resolve(world, v) is not None)}
    if named:
        out["objects"] = {v: verdict(world, monitor, n, held_now, status, shared["knocked_over"])
                          for v, n in sorted(named.items())}
    out.update(world.pour_counts())
    return out


OBJECT_PARAM = "object"
"""The param that names the object a tree handles (pick, place, pour, manipulation)."""


def resolve(world: SimWorld, asked: str) -> str | None:
    """Return the object ``asked`` names: that name, else the one with that label the tree picked
    (the world's target), else one held, else the first by name; None when there is none."""
    if asked in world.objects:
        return asked
    same = sorted(n for n, o in world.objects.items() if o.label == asked)
    if not same:
        return None
    if world.target in same:
        return world.target
    held = {world.body_names().get(b) for b in world.gripper.touching()}
    return next((n for n in same if n in held), same[0])


def verdict(world: SimWorld, monitor: Monitor, name: str | None, held_now: list[str], status: str | None,
            knocked: list[str]) -> dict[str, Any]:
    """Return the judgement of one object (all false or None when ``name`` is None: not in the scene)."""
    out: dict[str, Any] = {"target": name, "lifted": False, "lift_height": 0.0, "held": False, "held_for_s": 0.0,
                           "rests_on": None, "placed_upright": None, "placed_on": None, "place_clearance": None,
                           "placed_clear": None, "placed_ok": None, "arm_collisions": monitor.collisions(name),
                           "clean": name is not None and monitor.clean(name) and not knocked}
    if name is None:
        return out
    since = monitor.held_since.get(name)
    surface = placed_on(world, name)
    gap = clearance(world, name)
    out.update(lifted=lifted(world, name), lift_height=round(lift_height(world, name), 4), held=name in held_now,
               held_for_s=round(world.now - since, 4) if since is not None else 0.0, rests_on=surface,
               place_clearance=None if gap is None else round(gap, 4))
    if name in monitor.carried and name not in held_now:
        clear = gap is None or gap >= PLACE_CLEARANCE
        out.update(placed_upright=surface is not None, placed_on=surface, placed_clear=clear,
                   placed_ok=(surface == "table" and clear and not out["arm_collisions"]
                              and status in (None, "SUCCESS")))
    return out


def _tilt(world: SimWorld, name: str) -> float:
    now = quat_matrix(world.objects[name].pose().orientation)[:, 2]
    start = quat_matrix(world.rest_orientation[name])[:, 2]
    return math.acos(max(-1.0, min(1.0, float(now @ start))))
