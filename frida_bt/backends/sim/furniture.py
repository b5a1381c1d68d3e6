"""Static furniture: the table in front of the arm, an optional shelf, FRIDA's mobile base.

All are fixed compounds of boxes.  The floor is collision-only, with no
visual: the camera's render time is pixel fill, and a large textured plane
alone costs ~65 ms at 640x480 (stack notes section 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from frida_bt.types import CollisionObject, Pose

from .objects import Part, _shape

TABLE_THICKNESS = 0.03
TABLE_LEG = 0.04
TABLE_HEIGHT = 0.70
"""Leg length below the top, metres (visual; nothing stands on the floor)."""


@dataclass(frozen=True)
class Table:
    """A table: the top surface at ``top_z``, centred at ``centre`` (x, y), ``size`` (x, y) in metres."""

    centre: tuple[float, float]
    size: tuple[float, float]
    top_z: float
    body_id: int = -1

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Return whether (x, y) lies on the top, at least ``margin`` metres inside its edge."""
        return (abs(x - self.centre[0]) <= self.size[0] / 2 - margin
                and abs(y - self.centre[1]) <= self.size[1] / 2 - margin)


@dataclass(frozen=True)
class Shelf:
    """An open shelf: boards at ``levels`` (z of each board's top), footprint centre/size like the table."""

    centre: tuple[float, float]
    size: tuple[float, float]
    levels: tuple[float, ...]
    height: float
    body_id: int = -1

    @property
    def top_z(self) -> float:
        """z of the lowest board's top, metres (what ``world.shelf.top_z`` reads)."""
        return self.levels[0]


def build_table(p: Any, client: int, centre: tuple[float, float], size: tuple[float, float],
                top_z: float = 0.0) -> Table:
    """Create the table as one fixed body and return it."""
    sx, sy = size
    parts = [Part("box", (sx, sy, TABLE_THICKNESS), (0.0, 0.0, -TABLE_THICKNESS / 2))]
    for ix in (-1, 1):
        for iy in (-1, 1):
            x, y = ix * (sx / 2 - TABLE_LEG), iy * (sy / 2 - TABLE_LEG)
            parts.append(Part("box", (TABLE_LEG, TABLE_LEG, TABLE_HEIGHT), (x, y, -TABLE_HEIGHT / 2)))
    body = _fixed(p, client, tuple(parts), (centre[0], centre[1], top_z), (0.55, 0.38, 0.25, 1.0))
    p.changeDynamics(body, -1, lateralFriction=0.8, physicsClientId=client)
    return Table(centre, size, top_z, body)


def build_shelf(p: Any, client: int, centre: tuple[float, float], size: tuple[float, float],
                levels: tuple[float, ...], height: float) -> Shelf:
    """Create an open-front shelf (boards, sides, back) whose front faces the arm (+y)."""
    sx, sy = size
    t = 0.02
    base = levels[0]
    parts = [Part("box", (sx, sy, t), (0.0, 0.0, z - base - t / 2)) for z in levels]
    parts.append(Part("box", (sx, t, height), (0.0, -sy / 2 + t / 2, height / 2 - t)))
    for side in (-1, 1):
        parts.append(Part("box", (t, sy, height), (side * (sx / 2 - t / 2), 0.0, height / 2 - t)))
    parts.append(Part("box", (sx, sy, t), (0.0, 0.0, height - t - t / 2)))
    body = _fixed(p, client, tuple(parts), (centre[0], centre[1], base), (0.85, 0.8, 0.7, 1.0))
    p.changeDynamics(body, -1, lateralFriction=0.8, physicsClientId=client)
    return Shelf(centre, size, tuple(levels), height, body)


def build_floor(p: Any, client: int, top_z: float) -> int:
    """Create an invisible floor under the table (collision only: it costs no render time)."""
    shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    # Without a visual shape TinyRenderer draws the collision plane; give it a
    # speck of a visual far below instead.
    speck = p.createVisualShape(p.GEOM_SPHERE, radius=1e-4, visualFramePosition=[0.0, 0.0, -50.0],
                                physicsClientId=client)
    z = top_z - TABLE_THICKNESS - TABLE_HEIGHT
    return int(p.createMultiBody(0.0, shape, speck, [0.0, 0.0, z], physicsClientId=client))


MOBILE_BASE_HEIGHT = 0.521
"""FRIDA's omni base: the arm's link_base stands this high above the floor, metres."""


def _mobile_base_box(height: float) -> Part:
    return Part("box", (0.30, 0.36, height - 0.01), (0.0, 0.10, -height / 2 - 0.005))


def build_mobile_base(p: Any, client: int, height: float = MOBILE_BASE_HEIGHT) -> int:
    """Create a column standing for FRIDA's omni base under the arm (visual context, collides)."""
    return _fixed(p, client, (_mobile_base_box(height),), (0.0, 0.0, 0.0), (0.25, 0.25, 0.28, 1.0))


def mobile_base_object(height: float = MOBILE_BASE_HEIGHT, below_arm: float = 0.02) -> CollisionObject:
    """The base column as a planning-scene box (link_base frame), its top ``below_arm`` lower.

    The arm's own link_base rests on the column; lowered, the padded box does not touch it,
    and nothing of the arm but link_base can reach that sliver under it.
    """
    box = _mobile_base_box(height)
    x, y, z = box.size
    cx, cy, cz = box.position
    return CollisionObject("mobile_base", "box", Pose((cx, cy, cz - below_arm / 2)), (x, y, z - below_arm))


def _fixed(p: Any, client: int, parts: tuple[Part, ...], position: tuple[float, float, float],
           rgba: tuple[float, float, float, float]) -> int:
    body = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=_shape(p, client, parts, True),
                             baseVisualShapeIndex=_shape(p, client, parts, False), basePosition=position,
                             physicsClientId=client)
    p.changeVisualShape(body, -1, rgbaColor=list(rgba), physicsClientId=client)
    return int(body)
