"""The object library: household objects as compounds of convex parts, and their spawning.

Each :class:`ObjectSpec` lists convex :class:`Part` s in the object's own
frame, whose origin is the centre of its bounding box (also the centre of
mass, so knocked-over objects tip realistically).  Containers (cup, mug, bowl)
are a base disc plus a ring of wall boxes, so particles and objects really sit
inside them: Bullet would otherwise turn a concave mesh into its convex hull.
Masses are those of real, empty household items; friction is 1.0 on anything
the gripper holds (Bullet multiplies coefficients, 0.3 x 0.3 drops objects).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from frida_bt.types import Pose


@dataclass(frozen=True)
class Part:
    """One convex piece: 'box' (full sizes x, y, z), 'cylinder' (radius, height) or 'sphere' (radius,)."""

    shape: str
    size: tuple[float, ...]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw: float = 0.0


@dataclass(frozen=True)
class FileSource:
    """A mesh or URDF file an object is made from, and how it is scaled.

    ``offset`` is the file frame's origin seen from the object's centre (the
    centre of its box), metres, so the body's origin is that centre as for the
    library's objects.
    """

    kind: str
    """'mesh' (an OBJ: a convex decomposition collides, the mesh is seen) or 'urdf'."""
    path: str
    scale: tuple[float, float, float]
    offset: tuple[float, float, float]


FILE_KINDS = ("mesh", "urdf")
DEFAULT_FILE_MASS = 0.1
"""kg, for a mesh without ``mass`` (a URDF has its root link's unless the scene gives one)."""


@dataclass(frozen=True)
class ObjectSpec:
    """A library object: detection label, envelope primitive, parts, mass and friction.

    ``shape``/``dimensions`` describe the envelope as a CollisionObject would:
    box (x, y, z) full sizes, cylinder (radius, height), sphere (radius,).
    """

    kind: str
    label: str
    shape: str
    dimensions: tuple[float, ...]
    parts: tuple[Part, ...]
    mass: float
    rgba: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    """One colour per object: TinyRenderer ignores per-part colours of a shape array."""
    friction: float = 1.0
    graspable: bool = True
    container: bool = False
    grasp: str = "top"
    """How a scripted grasp takes it: 'top', 'side' or 'rim' (tests and docs)."""
    source: FileSource | None = None
    """Where a team's own object comes from (a mesh or URDF file); None for the library's compounds."""

    @property
    def height(self) -> float:
        """Envelope height, metres."""
        return self.dimensions[-1] if self.shape != "sphere" else 2 * self.dimensions[0]

    @property
    def inner_radius(self) -> float:
        """Radius of a container's inside, metres (0 for solids)."""
        return self.dimensions[0] - WALL if self.container else 0.0


WALL = 0.005
"""Container wall thickness, metres."""
BASE = 0.006
"""Container base thickness, metres."""


def _container(radius: float, height: float, segments: int = 15) -> tuple[Part, ...]:
    # A base disc and a ring of boxes whose chords overlap so nothing leaks through.
    parts = [Part("cylinder", (radius, BASE), (0.0, 0.0, -height / 2 + BASE / 2))]
    chord = 2.0 * radius * math.tan(math.pi / segments) + 0.002
    r = radius - WALL / 2
    for k in range(segments):
        a = 2.0 * math.pi * k / segments
        parts.append(Part("box", (WALL, chord, height - BASE), (r * math.cos(a), r * math.sin(a), BASE / 2), a))
    return tuple(parts)


def _bottle(radius: float, height: float) -> tuple[Part, ...]:
    body_h, neck = height * 0.8, (0.014, height * 0.2)
    return (Part("cylinder", (radius, body_h), (0, 0, -height / 2 + body_h / 2)),
            Part("cylinder", neck, (0, 0, height / 2 - neck[1] / 2)))


def _cutlery(head: tuple[float, float, float], handle_length: float) -> tuple[Part, ...]:
    # Long axis is +x; the handle is the thicker part, as on real cutlery, and both
    # rest on the table (the box's bottom face is the object's bottom).
    total = handle_length + head[0]
    handle = Part("box", (handle_length, 0.016, 0.010), (-total / 2 + handle_length / 2, 0.0, 0.0))
    return (handle, Part("box", head, (total / 2 - head[0] / 2, 0.0, -0.005 + head[2] / 2)))


def _mug(radius: float, height: float) -> tuple[Part, ...]:
    x = -(radius + 0.012)
    handle = (Part("box", (0.03, 0.012, 0.012), (x, 0, 0.03)), Part("box", (0.03, 0.012, 0.012), (x, 0, -0.03)),
              Part("box", (0.012, 0.012, 0.072), (x - 0.012, 0, 0.0)))
    return _container(radius, height, 12) + handle


def _solid(shape: str, size: tuple[float, ...]) -> tuple[Part, ...]:
    return (Part(shape, size),)


_STEEL = (0.7, 0.7, 0.75, 1.0)

LIBRARY: dict[str, ObjectSpec] = {
    "bottle": ObjectSpec("bottle", "bottle", "cylinder", (0.0325, 0.20), _bottle(0.0325, 0.20), 0.35,
                         (0.2, 0.5, 0.9, 1.0), grasp="side"),
    "can": ObjectSpec("can", "can", "cylinder", (0.033, 0.122), _solid("cylinder", (0.033, 0.122)), 0.35,
                      (0.9, 0.1, 0.1, 1.0), grasp="side"),
    "cup": ObjectSpec("cup", "cup", "cylinder", (0.036, 0.10), _container(0.036, 0.10), 0.12,
                      (0.95, 0.8, 0.2, 1.0), container=True, grasp="side"),
    "mug": ObjectSpec("mug", "mug", "cylinder", (0.04, 0.095), _mug(0.04, 0.095), 0.30,
                      (0.8, 0.25, 0.5, 1.0), container=True, grasp="side"),
    "bowl": ObjectSpec("bowl", "bowl", "cylinder", (0.08, 0.065), _container(0.08, 0.065), 0.25,
                       (0.3, 0.7, 0.4, 1.0), container=True, grasp="rim"),
    "plate": ObjectSpec("plate", "plate", "cylinder", (0.11, 0.015), _solid("cylinder", (0.11, 0.015)), 0.40,
                        (0.95, 0.95, 0.9, 1.0), graspable=False),
    "fork": ObjectSpec("fork", "fork", "box", (0.19, 0.025, 0.010), _cutlery((0.07, 0.025, 0.004), 0.12), 0.04,
                       _STEEL, grasp="flat"),
    "knife": ObjectSpec("knife", "knife", "box", (0.21, 0.020, 0.010), _cutlery((0.10, 0.020, 0.003), 0.11), 0.05,
                        _STEEL, grasp="flat"),
    "spoon": ObjectSpec("spoon", "spoon", "box", (0.18, 0.040, 0.010), _cutlery((0.06, 0.040, 0.008), 0.12), 0.04,
                        _STEEL, grasp="flat"),
    "apple": ObjectSpec("apple", "apple", "sphere", (0.037,), _solid("sphere", (0.037,)), 0.18, (0.8, 0.1, 0.1, 1.0)),
    "juice_box": ObjectSpec("juice_box", "juice_box", "box", (0.06, 0.04, 0.11), _solid("box", (0.06, 0.04, 0.11)),
                            0.22, (1.0, 0.55, 0.1, 1.0), grasp="side"),
    "sponge": ObjectSpec("sponge", "sponge", "box", (0.09, 0.06, 0.03), _solid("box", (0.09, 0.06, 0.03)), 0.03,
                         (0.95, 0.9, 0.2, 1.0)),
}
"""Every object a scene may name, by kind."""

DISTRACTORS = ("apple", "juice_box", "sponge")


def object_spec(entry: dict[str, Any]) -> ObjectSpec:
    """Return the spec of a scene's object entry: a library kind, or a mesh or URDF file.

    Raises:
        KeyError: an unknown kind; MeshError: a file that cannot be used (the scene checker
            reports both with their place before this runs).
    """
    kind = str(entry.get("kind"))
    if kind not in FILE_KINDS:
        return LIBRARY[kind]
    return _file_spec(kind, str(entry["path"]), _scale(entry.get("scale", 1.0)), entry.get("mass"),
                      entry.get("friction"), str(entry.get("label") or Path(str(entry["path"])).stem))


def name_base(entry: dict[str, Any]) -> str:
    """Return what an unnamed object is called: its kind, or a file object's label (bottle, bottle_2, ...)."""
    kind = str(entry.get("kind"))
    return kind if kind not in FILE_KINDS else str(entry.get("label") or Path(str(entry.get("path"))).stem)


def _scale(value: Any) -> tuple[float, float, float]:
    if isinstance(value, (int, float)):
        return float(value), float(value), float(value)
    x, y, z = (float(v) for v in value)
    return x, y, z


@functools.lru_cache(maxsize=256)
def _file_spec(kind: str, path: str, scale: tuple[float, float, float], mass: float | None,
               friction: float | None, label: str) -> ObjectSpec:
    from .meshes import bounds, mesh_points, urdf_mass, urdf_points

    points = mesh_points(path, scale) if kind == "mesh" else urdf_points(path, scale[0])
    if mass is None:
        mass = DEFAULT_FILE_MASS if kind == "mesh" else urdf_mass(path)
    lo, hi = bounds(points)
    centre = (lo + hi) / 2
    cx, cy, cz = (float(c) for c in -centre)
    source = FileSource(kind, path, scale, (cx, cy, cz))
    return ObjectSpec(kind, label, "box", tuple(float(d) for d in hi - lo), (),
                      float(mass),
                      friction=1.0 if friction is None else float(friction), source=source)


@dataclass
class SimObject:
    """An object in the world: its spec, pybullet body, and ground-truth pose."""

    name: str
    spec: ObjectSpec
    body_id: int
    _p: Any = field(repr=False)
    _client: int = field(repr=False)

    @property
    def label(self) -> str:
        """The detection label."""
        return self.spec.label

    @property
    def shape(self) -> str:
        """Envelope primitive: 'box', 'cylinder' or 'sphere'."""
        return self.spec.shape

    @property
    def dimensions(self) -> tuple[float, ...]:
        """Envelope dimensions, metres (CollisionObject convention)."""
        return self.spec.dimensions

    @property
    def mass(self) -> float:
        """Mass, kg."""
        return self.spec.mass

    def pose(self) -> Pose:
        """Return the ground-truth pose of the object's centre in link_base."""
        pos, orn = self._p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._client)
        (x, y, z), (qx, qy, qz, qw) = pos, orn
        return Pose((float(x), float(y), float(z)), (float(qx), float(qy), float(qz), float(qw)))

    def velocity(self) -> tuple[float, float]:
        """Return the linear (m/s) and angular (rad/s) speed."""
        lin, ang = self._p.getBaseVelocity(self.body_id, physicsClientId=self._client)
        return math.dist(lin, (0, 0, 0)), math.dist(ang, (0, 0, 0))

    points: Any = field(default=None, repr=False)
    """A file object's collision points in its body frame: Bullet's box of a turned mesh hull is loose
    by centimetres, so its bottom is found from these (None for the library's compounds)."""

    def bottom_z(self) -> float:
        """Return the lowest z of the object, metres (of its bounding box for the library's objects)."""
        if self.points is None:
            return float(self._p.getAABB(self.body_id, physicsClientId=self._client)[0][2])
        pos, orn = self._p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._client)
        rot = self._p.getMatrixFromQuaternion(orn)
        return float(pos[2] + min(rot[6] * x + rot[7] * y + rot[8] * z for x, y, z in self.points))


def spawn(p: Any, client: int, name: str, spec: ObjectSpec, pose: Pose) -> SimObject:
    """Create ``spec`` as a dynamic pybullet body whose centre is at ``pose`` and return it."""
    if spec.source is None:
        body = p.createMultiBody(
            baseMass=spec.mass,
            baseCollisionShapeIndex=_shape(p, client, spec.parts, collision=True),
            baseVisualShapeIndex=_shape(p, client, spec.parts, collision=False),
            basePosition=pose.position, baseOrientation=pose.orientation, physicsClientId=client)
        p.changeVisualShape(body, -1, rgbaColor=list(spec.rgba), physicsClientId=client)
    else:
        body = (_spawn_mesh if spec.source.kind == "mesh" else _spawn_urdf)(p, client, spec, pose)
    # Sleeping lets objects at rest drop out of the solver (halves the step time
    # of a resting scene); anything active that touches them wakes them.
    p.changeDynamics(body, -1, lateralFriction=spec.friction, spinningFriction=0.001, rollingFriction=0.0005,
                     restitution=0.0, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=client)
    return SimObject(name, spec, body, p, client, _body_points(p, client, spec, body))


def _body_points(p: Any, client: int, spec: ObjectSpec, body: int) -> list[tuple[float, float, float]] | None:
    # The points of the file's hull, from the file frame to the body's (centre of mass) frame.
    if spec.source is None:
        return None
    from .meshes import hull_points

    src = spec.source
    inertial = p.getDynamicsInfo(body, -1, physicsClientId=client)[3] if src.kind == "urdf" else (0.0, 0.0, 0.0)
    shift = src.offset if src.kind == "mesh" else tuple(-c for c in inertial)
    return [(x + shift[0], y + shift[1], z + shift[2]) for x, y, z in hull_points(src.kind, src.path, src.scale)]


def _spawn_mesh(p: Any, client: int, spec: ObjectSpec, pose: Pose) -> int:
    from .meshes import decomposition

    src = spec.source
    assert src is not None
    frame = [o * 1.0 for o in src.offset]
    collision = p.createCollisionShape(p.GEOM_MESH, fileName=str(decomposition(src.path)), meshScale=list(src.scale),
                                       collisionFramePosition=frame, physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_MESH, fileName=src.path, meshScale=list(src.scale),
                                 visualFramePosition=frame, physicsClientId=client)
    return int(p.createMultiBody(baseMass=spec.mass, baseCollisionShapeIndex=collision,
                                 baseVisualShapeIndex=visual, basePosition=pose.position,
                                 baseOrientation=pose.orientation, physicsClientId=client))


def _spawn_urdf(p: Any, client: int, spec: ObjectSpec, pose: Pose) -> int:
    src = spec.source
    assert src is not None
    # The URDF's frame sits at ``offset`` from the object's centre, turned with the object.
    origin, _ = p.multiplyTransforms(pose.position, pose.orientation, src.offset, (0.0, 0.0, 0.0, 1.0))
    body = int(p.loadURDF(src.path, list(origin), list(pose.orientation), globalScaling=src.scale[0],
                          physicsClientId=client))
    p.changeDynamics(body, -1, mass=spec.mass, physicsClientId=client)
    return body


MAX_PARTS = 16
"""pybullet keeps only the first 16 shapes of a shape array (silently), so no object may have more."""


def _shape(p: Any, client: int, parts: tuple[Part, ...], collision: bool) -> int:
    if len(parts) > MAX_PARTS:
        raise ValueError(f"a body may have at most {MAX_PARTS} convex parts, got {len(parts)}")
    kinds = {"box": p.GEOM_BOX, "cylinder": p.GEOM_CYLINDER, "sphere": p.GEOM_SPHERE}
    args: dict[str, list[Any]] = {"shapeTypes": [], "radii": [], "halfExtents": [], "lengths": [],
                                  "frame_positions": [], "frame_orientations": []}
    for part in parts:
        args["shapeTypes"].append(kinds[part.shape])
        args["radii"].append(part.size[0] if part.shape != "box" else 0.0)
        args["halfExtents"].append([s / 2 for s in part.size] if part.shape == "box" else [0.0, 0.0, 0.0])
        args["lengths"].append(part.size[1] if part.shape == "cylinder" else 0.0)
        args["frame_positions"].append(list(part.position))
        args["frame_orientations"].append([0.0, 0.0, math.sin(part.yaw / 2), math.cos(part.yaw / 2)])
    common = {"shapeTypes": args["shapeTypes"], "radii": args["radii"], "halfExtents": args["halfExtents"],
              "lengths": args["lengths"], "physicsClientId": client}
    if collision:
        return int(p.createCollisionShapeArray(collisionFramePositions=args["frame_positions"],
                                               collisionFrameOrientations=args["frame_orientations"], **common))
    return int(p.createVisualShapeArray(visualFramePositions=args["frame_positions"],
                                        visualFrameOrientations=args["frame_orientations"], **common))
