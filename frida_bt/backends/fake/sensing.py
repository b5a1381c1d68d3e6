"""Fake Perception, Grasping and Placing over the fake world.

Detections are the objects' centroids, clusters are points on their box
faces (with seeded millimetre noise), grasps are five ranked candidates around
the cluster, place points are free cells of a coarse grid on the table.
"""

from __future__ import annotations

import math

import numpy as np

from frida_bt.backends.fake.world import LOW_BODY, LOW_STEP, TABLE_Z, FakeObject, FakeWorld
from frida_bt.constants import FLAT_OBJECT_NAMES, GRIPPER_MAX_OPENING, RIM_OBJECT_NAMES
from frida_bt.errors import BackendError
from frida_bt.types import (Cluster, CollisionObject, Code, Detection, FailureKind, Grasp, PlaceRequest, PlaneCloud,
                            Point, Pose)

FAR_POINT = (0.0, -1.5, 0.10)
"""Where a scripted 'far' detection lies: beyond PICK_MAX_DISTANCE, metres."""


def box_points(o: FakeObject, step: float = 0.01) -> np.ndarray:
    """Return points on the box's top and four side faces (what a camera above sees), (N, 3) float64."""
    (cx, cy, cz), (sx, sy, sz) = o.centroid, o.size
    xs = np.linspace(cx - sx / 2, cx + sx / 2, max(2, int(sx / step) + 1))
    ys = np.linspace(cy - sy / 2, cy + sy / 2, max(2, int(sy / step) + 1))
    zs = np.linspace(cz - sz / 2, cz + sz / 2, max(2, int(sz / step) + 1))
    top = np.array([(x, y, cz + sz / 2) for x in xs for y in ys])
    sides = [(x, y, z) for z in zs for x in xs for y in (ys[0], ys[-1])]
    sides += [(x, y, z) for z in zs for y in ys for x in (xs[0], xs[-1])]
    return np.ascontiguousarray(np.vstack([top, np.array(sides)]), dtype=np.float64)


def _box(o: FakeObject, oid: str) -> CollisionObject:
    return CollisionObject(oid, "box", Pose(o.centroid), o.size)


def grasp_frame(approach: tuple[float, float, float], closing: tuple[float, float, float]) -> tuple[float, ...]:
    """Return the xyzw orientation whose +z is ``approach`` and +y ``closing`` (orthonormal)."""
    z, y = np.asarray(approach, float), np.asarray(closing, float)
    m = np.eye(4)
    m[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    return Pose.from_matrix(m).orientation


class FakePerception:
    """Perception over the fake world."""

    def __init__(self, world: FakeWorld, rng: np.random.Generator) -> None:
        self.world, self._rng = world, rng

    def detect(self, label: str):  # noqa: ANN201 - Job[Detection]
        """Return a job finding ``label`` at its centroid (scripted 'far': 1.5 m away)."""
        def effect(outcome):  # noqa: ANN001, ANN202
            if outcome.kind == "far":
                return Detection(label, Point(FAR_POINT), 0.9, (300, 200, 340, 260))
            return Detection(label, Point(self.world.find(label).centroid), 0.9, (300, 200, 340, 260))
        return self.world.job("detect", effect)

    def pick_cloud(self, label: str, point: Point):  # noqa: ANN201 - Job[Cluster]
        """Return a job clustering the object at ``point``: box points, table plane, primitives."""
        def effect(_):  # noqa: ANN001, ANN202
            target = self.world.nearest(point.xyz, 0.05)
            if target is None:
                raise BackendError(FailureKind.PERCEPTION, Code.NO_CLUSTER, f"nothing at {point.xyz}")
            pts = box_points(target) + self._rng.normal(0.0, 0.001, (1, 3))
            others = [o for o in self.world.objects.values() if o.label != target.label]
            other_pts = np.vstack([box_points(o, 0.03) for o in others]) if others else np.zeros((0, 3))
            table = CollisionObject("table", "box", Pose((0.0, -0.5, TABLE_Z - 0.0125)), (1.5, 1.0, 0.025))
            prims = (table, _box(target, target.label)) + tuple(_box(o, f"other_{i}") for i, o in enumerate(others))
            return Cluster(target.label, pts, (0.0, 0.0, 1.0, -TABLE_Z), other_pts, prims,
                           np.vstack([pts, other_pts]))
        return self.world.job("pick_cloud", effect)

    def place_cloud(self, request: PlaceRequest):  # noqa: ANN201 - Job[PlaneCloud]
        """Return a job giving the table plane with the standing objects as obstacles."""
        def effect(_):  # noqa: ANN001, ANN202
            g = np.linspace(-0.5, 0.5, 21)
            pts = np.array([(x, y, TABLE_Z) for x in g for y in g - 0.5], dtype=np.float64)
            standing = [box_points(o, 0.03) for o in self.world.objects.values() if o.label != self.world.held]
            obstacles = np.vstack(standing) if standing else np.zeros((0, 3))
            return PlaneCloud(pts, (0.0, 0.0, 1.0, -TABLE_Z), TABLE_Z, obstacles)
        return self.world.job("place_cloud", effect)

    def flat_grasp(self, label: str, samples: int):  # noqa: ANN201 - Job[Pose]
        """Return a job estimating a top-down grasp across a flat object's long axis."""
        def effect(_):  # noqa: ANN001, ANN202
            o = self.world.find(label)
            long_x = o.size[0] >= o.size[1]
            if label not in FLAT_OBJECT_NAMES or max(o.size[:2]) < 2.0 * min(o.size[:2]):
                raise BackendError(FailureKind.PERCEPTION, Code.NOT_ELONGATED, f"'{label}' is not elongated")
            closing = (0.0, 1.0, 0.0) if long_x else (1.0, 0.0, 0.0)
            return Pose((o.centroid[0], o.centroid[1], TABLE_Z + 0.003), grasp_frame((0.0, 0.0, -1.0), closing))
        return self.world.job("flat_grasp", effect)

    def rim_grasp(self, label: str, samples: int):  # noqa: ANN201 - Job[Pose]
        """Return a job estimating a top-down grasp on the rim nearest the robot."""
        def effect(_):  # noqa: ANN001, ANN202
            o = self.world.find(label)
            if label not in RIM_OBJECT_NAMES:
                raise BackendError(FailureKind.PERCEPTION, Code.NO_GRASP, f"'{label}' has no rim")
            radial = np.array(o.centroid[:2]) / max(np.linalg.norm(o.centroid[:2]), 1e-9)
            x, y = np.array(o.centroid[:2]) - radial * o.size[0] / 2
            return Pose((float(x), float(y), o.top), grasp_frame((0.0, 0.0, -1.0), (*radial, 0.0)))
        return self.world.job("rim_grasp", effect)


class FakeGrasping:
    """Five ranked grasps around the cluster: top-down yaws (top, low), or frontal heights.

    A body wider than the hand has no grasp, unless it is low and the config is ``low``.
    """

    def __init__(self, world: FakeWorld) -> None:
        self.world = world

    def grasps(self, cluster: Cluster, config: str, max_candidates: int):  # noqa: ANN201
        """Return a job ranking up to five grasps, best first."""
        def effect(_):  # noqa: ANN001, ANN202
            c = cluster.points.mean(axis=0)
            top, low = float(cluster.points[:, 2].max()), float(cluster.points[:, 2].min())
            width = float(min(np.ptp(cluster.points[:, 0]), np.ptp(cluster.points[:, 1])))
            if config == "low" and top - low <= LOW_BODY:
                width = min(width, LOW_STEP)  # a step of the slab, not its whole width
            if width > GRIPPER_MAX_OPENING:
                raise BackendError(FailureKind.PLANNING, Code.NO_GRASP, f"'{cluster.label}' is wider than the hand")
            out = []
            for i in range(min(5, max_candidates)):
                if config in ("top", "low"):
                    yaw = math.radians(30.0 * i)
                    approach, closing = (0.0, 0.0, -1.0), (math.cos(yaw), math.sin(yaw), 0.0)
                    position = (float(c[0]), float(c[1]), max(top - 0.02, low + 0.005))
                else:
                    d = np.array([c[0], c[1], 0.0]) / max(float(np.linalg.norm(c[:2])), 1e-9)
                    approach, closing = tuple(d), (float(-d[1]), float(d[0]), 0.0)
                    position = (float(c[0]), float(c[1]), low + (top - low) * (0.5 + 0.08 * i))
                pose = Pose(position, grasp_frame(approach, closing))
                out.append(Grasp(pose, width, round(0.9 - 0.1 * i, 3), approach, config))
            return tuple(out)
        return self.world.job("grasps", effect)


class FakePlacing:
    """Free cells of a 5 cm grid on the table, ranked by the request."""

    SIDES = {"front": (0.0, -1.0), "back": (0.0, 1.0), "left": (1.0, 0.0), "right": (-1.0, 0.0)}
    """Unit xy directions in link_base: the robot faces -y, so its left (REP-103 +y) is +x here."""

    def __init__(self, world: FakeWorld) -> None:
        self.world = world

    def place_points(self, plane: PlaneCloud, request: PlaceRequest, max_candidates: int):  # noqa: ANN201
        """Return a job ranking free table cells."""
        def effect(_):  # noqa: ANN001, ANN202
            free = [(x, y) for x in np.arange(-0.30, 0.301, 0.05) for y in np.arange(-0.30, -0.701, -0.05)
                    if self._free(x, y, request.object_radius + request.clearance)]
            key = self._ranking(request)
            ranked = sorted(free, key=key)[:max_candidates]
            if not ranked:
                raise BackendError(FailureKind.PLANNING, Code.NO_PLACE_POINT, "no free cell on the table")
            # + 0.0 turns a rounded -0.0 into 0.0, so points print and compare cleanly
            return tuple(Point((round(float(x), 3) + 0.0, round(float(y), 3) + 0.0, float(plane.height)))
                         for x, y in ranked)
        return self.world.job("place_points", effect)

    def snap_to_plane(self, point: Point, plane: PlaneCloud):  # noqa: ANN201 - Job[Point]
        """Return a job putting the point on the plane."""
        a, b, c, d = plane.plane
        x, y, _ = point.xyz
        return self.world.job("snap_to_plane", lambda _: Point((x, y, -(a * x + b * y + d) / c), point.frame))

    def _free(self, x: float, y: float, radius: float) -> bool:
        for o in self.world.objects.values():
            if o.label == self.world.held:
                continue
            if abs(x - o.centroid[0]) < o.size[0] / 2 + radius and abs(y - o.centroid[1]) < o.size[1] / 2 + radius:
                return False
        return True

    def _ranking(self, request: PlaceRequest):  # noqa: ANN202
        goal = (0.0, 0.0)
        if request.close_point is not None:
            gx, gy = request.close_point.xyz[:2]
            dx, dy = self.SIDES.get(request.side, (0.0, 0.0))
            goal = (gx + 0.15 * dx, gy + 0.15 * dy)
        elif not request.prefer_closest:
            goal = (0.0, -0.5)
        return lambda p: (round(math.dist(p, goal), 6), p)
