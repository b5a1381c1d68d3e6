"""Objects from files: OBJ meshes and URDFs read for their bounds, and convex decompositions of meshes.

Bullet collides a mesh as its convex hull, so a cup would be solid and an L
bracket a wedge.  A mesh object therefore collides as a set of convex parts
from CoACD (collision-aware approximate convex decomposition: it cuts where the
shape is concave and keeps the parts' hulls close to the surface, where
pybullet's built-in VHACD voxelises the mesh and leaves hulls that bridge
concavities).  A decomposition takes seconds, so it is written once to a cache
directory as an OBJ with one ``o`` group per part (pybullet makes a compound of
one hull per group), named by a hash of the mesh's bytes and the parameters.

Everything here but :func:`decomposition` needs numpy alone, so the scene
checker reads meshes for their size without pybullet or CoACD.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CACHE_ENV = "FRIDA_BT_CACHE"
"""Directory for the decompositions (default ``$XDG_CACHE_HOME/frida_bt``, else ``~/.cache/frida_bt``)."""
DECOMPOSITION = {"method": "coacd", "version": "1.0.14", "threshold": 0.05, "max_convex_hull": 16,
                 "resolution": 2000, "seed": 0}
"""CoACD's parameters (part of the cache key): concavity threshold 0.05 of the object's size, at most 16 parts."""
MIN_THICKNESS = 0.001
"""Metres: a mesh thinner than this in every direction of its flattest axis has no volume to collide with."""


class MeshError(ValueError):
    """A mesh or URDF file that cannot be used: unreadable, empty, or without volume."""


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh: vertices (n, 3) and faces (m, 3) of vertex indices."""

    vertices: np.ndarray
    faces: np.ndarray


@functools.lru_cache(maxsize=256)
def read_obj(path: str) -> Mesh:
    """Return the triangles of the Wavefront OBJ file at ``path`` (polygons are fanned into triangles)."""
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError as e:
        raise MeshError(f"cannot read {path}: {e.strerror}") from None
    vertices: list[list[float]] = []
    faces: list[list[int]] = []
    for number, line in enumerate(text.splitlines(), 1):
        fields = line.split()
        if not fields:
            continue
        try:
            if fields[0] == "v":
                vertices.append([float(c) for c in fields[1:4]])
            elif fields[0] == "f":
                idx = [_vertex_index(f, len(vertices)) for f in fields[1:]]
                faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
        except (ValueError, IndexError):
            raise MeshError(f"{path}:{number}: not an OBJ vertex or face: {line.strip()[:60]!r}") from None
    if not faces:
        raise MeshError(f"{path} has no faces (is it a Wavefront OBJ mesh?)")
    v, f = np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise MeshError(f"{path} has vertices that are not three numbers each")
    if not np.isfinite(v[np.unique(f)]).all():
        raise MeshError(f"{path} has faces on vertices that are not finite numbers (nan or inf)")
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError(f"{path} has faces that name vertices it does not have")
    return Mesh(v, f)


def _vertex_index(field: str, count: int) -> int:
    i = int(field.split("/")[0])
    return i - 1 if i > 0 else count + i  # OBJ counts from 1; negative indices count back


def thickness(points: np.ndarray) -> float:
    """Return the extent in metres of ``points`` along their flattest direction (0 for a plane)."""
    centred = points - points.mean(axis=0)
    normal = np.linalg.svd(centred, full_matrices=False)[2][-1]
    return float(np.ptp(centred @ normal))


def mesh_points(path: str, scale: tuple[float, float, float]) -> np.ndarray:
    """Return the vertices of the OBJ at ``path``, scaled; MeshError if it has no volume."""
    points = read_obj(path).vertices * np.asarray(scale)
    if thickness(points) < MIN_THICKNESS:
        raise MeshError(f"{path} has zero volume at scale {_fmt(scale)}: all its vertices lie in one plane")
    return points


@functools.lru_cache(maxsize=256)
def hull_points(kind: str, path: str, scale: tuple[float, float, float]) -> tuple[tuple[float, float, float], ...]:
    """Return the vertices of the convex hull of a mesh or URDF object's points, in its file's frame.

    The hull's vertices are the points extreme in some direction: the ones that can be lowest."""
    points = mesh_points(path, scale) if kind == "mesh" else urdf_points(path, scale[0])
    dirs = _sphere_directions(1000)
    extreme = np.unique(np.argmax(points @ dirs.T, axis=0))
    return tuple(tuple(float(c) for c in points[i]) for i in extreme)


def min_width(points: np.ndarray, seed: int = 0) -> float:
    """Return the least width of ``points`` over all directions, metres: what a parallel gripper must span
    to hold their convex hull however it is turned.

    2,000 evenly spread directions, then three rounds of refinement around the
    best (the error is a fraction of a millimetre for objects of a few centimetres).
    """
    rng = np.random.default_rng(seed)
    dirs = np.vstack([np.eye(3), _sphere_directions(2000)])
    best = dirs[np.argmin(np.ptp(points @ dirs.T, axis=0))]
    for spread in (0.03, 0.01, 0.003):
        trial = best + rng.normal(0.0, spread, (300, 3))
        trial = np.vstack([best, trial / np.linalg.norm(trial, axis=1, keepdims=True)])
        best = trial[np.argmin(np.ptp(points @ trial.T, axis=0))]
    return float(np.ptp(points @ best))


def grip_width(points: np.ndarray, depth: float, directions: int = 500, angles: int = 36) -> float:
    """Return the least width, across some closing axis, of a part of the hull of ``points`` that the pads
    can close on: the cap ``depth`` deep on the side the hand comes from, over approaches from every side.

    The fingers reach past the part between the pads; what lies beyond their tips may be wider than the
    opening (a cone is held by its tip), so a narrow end or edge is enough.  The cap's hull is that of the
    vertices in it and of where the segments between vertices cross its cut, so it is exact for the hull.
    """
    i, j = np.triu_indices(len(points), 1)
    best = np.inf
    turns = np.linspace(0.0, np.pi, angles, endpoint=False)
    for a in _sphere_directions(directions):
        h = points @ a
        cut = h.min() + depth
        crossing = (h[i] <= cut) != (h[j] <= cut)
        ii, jj = i[crossing], j[crossing]
        t = ((cut - h[ii]) / (h[jj] - h[ii]))[:, None]
        cap = np.vstack([points[h <= cut], points[ii] + t * (points[jj] - points[ii])])
        u = np.cross(a, (1.0, 0.0, 0.0) if abs(a[0]) < 0.9 else (0.0, 1.0, 0.0))
        u /= np.linalg.norm(u)
        axes = np.outer(np.cos(turns), u) + np.outer(np.sin(turns), np.cross(a, u))  # closing axes across a
        best = min(best, float(np.ptp(cap @ axes.T, axis=0).min()))
    return best


def _sphere_directions(n: int) -> np.ndarray:
    # A Fibonacci sphere: n directions spread evenly.
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    r, a = np.sqrt(1 - z * z), np.pi * (1 + 5**0.5) * k
    return np.stack([r * np.cos(a), r * np.sin(a), z], axis=1)


def bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the low and high corners of ``points``' axis-aligned box."""
    return points.min(axis=0), points.max(axis=0)


@functools.lru_cache(maxsize=256)
def urdf_points(path: str, scale: float) -> np.ndarray:
    """Return points whose box is that of the root link's collision geometry of the URDF at ``path``.

    Meshes (OBJ), boxes, cylinders and spheres, each placed by its ``origin``;
    ``scale`` is pybullet's globalScaling.  MeshError when none can be read.
    """
    root = _root_link(path)
    clouds = [_collision_points(path, c, scale) for c in root.iter("collision")]
    if not clouds:
        raise MeshError(f"{path}: link '{root.get('name')}' has no <collision> geometry to stand on")
    points = np.vstack(clouds)
    if thickness(points) < MIN_THICKNESS:
        raise MeshError(f"{path} has zero volume at scale {scale:g}")
    return points


@functools.lru_cache(maxsize=256)
def _root_link(path: str) -> ET.Element:
    """Return the URDF's root link (the one no joint has as its child)."""
    try:
        robot = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise MeshError(f"{path} is not a readable URDF: {e}") from None
    children = {j.find("child").get("link") for j in robot.iter("joint") if j.find("child") is not None}
    roots = [link for link in robot.iter("link") if link.get("name") not in children]
    if robot.tag != "robot" or not roots:
        raise MeshError(f"{path} is not a URDF: no <robot> with a <link>")
    return roots[0]


def urdf_mass(path: str) -> float:
    """Return the mass in kg of the URDF's root link; MeshError when it declares none."""
    root = _root_link(path)
    mass = root.find("inertial/mass")
    value = _floats(path, mass.get("value", "")) if mass is not None else ()
    if len(value) != 1 or not value[0] > 0:
        raise MeshError(f"{path}: link '{root.get('name')}' has no positive <inertial><mass>; give the object a mass")
    return value[0]


def _collision_points(urdf: str, collision: ET.Element, scale: float) -> np.ndarray:
    geometry = collision.find("geometry")
    shape = None if geometry is None or len(geometry) == 0 else geometry[0]
    if shape is None:
        raise MeshError(f"{urdf}: a <collision> without <geometry>")
    numbers = _numbers(urdf, shape)
    if shape.tag == "mesh":
        filename = shape.get("filename", "")
        if "://" in filename or not filename.lower().endswith(".obj"):
            raise MeshError(f"{urdf}: collision mesh '{filename}' must be an .obj file path relative to the URDF")
        mesh_scale = numbers.get("scale", (1.0, 1.0, 1.0))
        local = read_obj(str(Path(urdf).parent / filename)).vertices * np.asarray(mesh_scale)
    elif shape.tag in ("box", "cylinder", "sphere"):
        half = {"box": lambda: np.asarray(numbers["size"]) / 2,
                "cylinder": lambda: np.array([numbers["radius"][0]] * 2 + [numbers["length"][0] / 2]),
                "sphere": lambda: np.array([numbers["radius"][0]] * 3)}[shape.tag]()
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    else:
        raise MeshError(f"{urdf}: unknown collision geometry <{shape.tag}>")
    origin = collision.find("origin")
    xyz = _floats(urdf, origin.get("xyz", "0 0 0")) if origin is not None else (0.0, 0.0, 0.0)
    rpy = _floats(urdf, origin.get("rpy", "0 0 0")) if origin is not None else (0.0, 0.0, 0.0)
    return (local @ _rpy(*rpy).T + np.asarray(xyz)) * scale


def _numbers(urdf: str, element: ET.Element) -> dict[str, tuple[float, ...]]:
    return {k: _floats(urdf, v) for k, v in element.attrib.items() if k != "filename"}


def _floats(urdf: str, text: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split())
    except ValueError:
        raise MeshError(f"{urdf}: expected numbers, got {text!r}") from None


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _fmt(scale: tuple[float, ...]) -> str:
    return " x ".join(f"{s:g}" for s in scale)


# --------------------------------------------------------------------------- decomposition


def cache_dir() -> Path:
    """Return the directory decompositions are cached in (created on first use)."""
    base = os.environ.get(CACHE_ENV) or str(
        Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "frida_bt")
    return Path(base) / "convex"


def cache_key(path: str) -> str:
    """Return the hash naming the decomposition of the mesh at ``path`` (its bytes and the parameters)."""
    digest = hashlib.sha256(Path(path).read_bytes())
    digest.update(json.dumps(DECOMPOSITION, sort_keys=True).encode())
    return digest.hexdigest()[:32]


def decomposition(path: str) -> Path:
    """Return an OBJ of convex parts of the mesh at ``path`` (one ``o`` group each), from the cache if there."""
    out = cache_dir() / f"{cache_key(path)}.obj"
    if out.is_file():
        return out
    import coacd

    mesh = read_obj(path)
    coacd.set_log_level("error")
    params = {k: v for k, v in DECOMPOSITION.items() if k not in ("method", "version")}
    parts = coacd.run_coacd(coacd.Mesh(mesh.vertices, mesh.faces.astype(np.int32)), **params)
    lines, base = [], 1
    for k, (verts, tris) in enumerate(parts):
        lines.append(f"o part_{k}")
        lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in verts]
        lines += [f"f {a + base} {b + base} {c + base}" for a, b, c in tris]
        base += len(verts)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(f".{os.getpid()}.tmp")  # parallel bench workers may decompose the same mesh
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(out)
    return out
