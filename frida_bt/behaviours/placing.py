"""Placing leaves: heatmap place points and snapping a point onto the plane.

FRIDA's heatmap_place_service and fix_position_to_plane.  Unlike FRIDA,
``close_to`` and ``side`` always reach the heatmap (FRIDA rebuilt the request
and dropped them), and a requested ``close_to`` whose object was not detected
fails instead of placing anywhere.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from frida_bt.backends.base import Job
from frida_bt.behaviours import geometry as geo
from frida_bt.behaviours.base import BEHAVIOURS, Action, Port, param
from frida_bt.blackboard import keys
from frida_bt.constants import HAND_BOX
from frida_bt.types import Code, Failure, FailureKind, PlaceRequest, Point

SIDES = ("", "close", "front", "back", "left", "right")
HAND_SPACING = 0.02
"""Largest gap between the hand points sent to the heatmap, metres (below its 1.5 cm margin x 2)."""


@BEHAVIOURS.register("heatmap_place")
class HeatmapPlace(Action):
    """Rank free place points on the plane (prefer_closest, close_to an object, on a side of it)."""

    @dataclass(frozen=True)
    class Params:
        prefer_closest: bool = param(True, doc="favour points near the arm base")
        close_to: str = param("", doc="label of an object to place near ('' = none); needs the close_target input")
        side: str = param("", doc="side of close_to to place on (REP-103: left is the robot's left)", choices=SIDES)
        max_candidates: int = param(3, doc="place points returned, best first", min=1, max=20)
        clearance: float = param(0.03, doc="free radius around the object beyond its own, m", min=0.0)
        object_radius: float = param(0.04, doc="footprint radius of the held object, m", min=0.0)

    PLANE = Port("plane", keys.PLANE, doc="the support plane")
    CLOSE_TO = Port("close_to", keys.CLOSE_TARGET, required=False, doc="detection of the close_to object")
    HELD = Port("held", keys.PICK_RESULT, required=False,
                doc="how the object is held: the hand that sets it down must fit too")
    PLACE_POINTS = Port("place_points", keys.PLACE_POINTS, doc="ranked place points")
    inputs = (PLANE, CLOSE_TO, HELD)
    outputs = (PLACE_POINTS,)
    needs = ("placing",)

    def start(self) -> Job[tuple[Point, ...]]:
        """Build the request (never dropping close_to) and ask the heatmap."""
        p = self.params
        close_point = None
        if p.close_to:
            close_point = self.read(self.CLOSE_TO).point
        request = PlaceRequest(prefer_closest=p.prefer_closest, close_to=p.close_to, close_point=close_point,
                               side=p.side, clearance=p.clearance, object_radius=p.object_radius,
                               hand=self.hand_points())
        return self.backends.placing.place_points(self.read(self.PLANE), request, p.max_candidates)

    def hand_points(self) -> tuple[tuple[float, float, float], ...]:
        """Return points filling HAND_BOX, turned as the object is held and set where the hand is when
        the object stands on the surface (the grasp frame its pick height above), or () when unknown."""
        if not self.ports.has("held"):
            return ()
        held = self.read(self.HELD)
        axes = [_spaced(lo, hi, HAND_SPACING) for lo, hi in HAND_BOX]
        lift = (0.0, 0.0, held.object_pick_height)
        return tuple(geo.add(geo.rotate(held.pick_pose.orientation, (x, y, z)), lift)
                     for x, y, z in itertools.product(*axes))

    def finish(self, value: tuple[Point, ...]) -> Failure | None:
        """Reject an empty answer; write the ranked points."""
        if not value:
            return Failure(FailureKind.PLANNING, Code.NO_PLACE_POINT, "the heatmap found no free place")
        self.write(self.PLACE_POINTS, tuple(value))
        return None


def _spaced(lo: float, hi: float, spacing: float) -> tuple[float, ...]:
    """Evenly spaced values from ``lo`` to ``hi`` inclusive, at most ``spacing`` apart."""
    n = max(1, math.ceil((hi - lo) / spacing))
    return tuple(lo + (hi - lo) * k / n for k in range(n + 1))


@BEHAVIOURS.register("snap_to_plane")
class SnapToPlane(Action):
    """Move the place point onto the support plane under it."""

    POINT = Port("point", keys.PLACE_POINT, doc="the point to snap")
    PLANE = Port("plane", keys.PLANE, doc="the support plane")
    SNAPPED = Port("snapped", keys.PLACE_POINT, doc="the snapped point")
    inputs = (POINT, PLANE)
    outputs = (SNAPPED,)
    needs = ("placing",)

    def start(self) -> Job[Point]:
        """Ask the placer to snap."""
        return self.backends.placing.snap_to_plane(self.read(self.POINT), self.read(self.PLANE))

    def finish(self, value: Point) -> Failure | None:
        """Write the snapped point back."""
        self.write(self.SNAPPED, value)
        return None
