"""Scene specs (YAML) and the seeded layout generator.

A scene spec names the furniture, the objects with x/y/yaw ranges, the
distractors and a clutter level; :func:`generate` turns a spec plus a seed
into a :class:`Layout` (exact poses), identically for the same seed.  Specs
come from ``scenes/<name>.yaml`` beside this module, from a YAML file path, or
from an already parsed mapping.  A spec::

    name: default
    table: {centre: [0.0, -0.535], size: [1.2, 0.83], top_z: 0.0}
    shelf: null                      # or {centre, size, levels, height}
    area: {x: [-0.22, 0.22], y: [-0.58, -0.32]}
    objects:
      - {kind: bottle, x: [-0.1, 0.1], y: [-0.5, -0.4], yaw: [0, 6.28]}
      - {kind: cup, name: my_cup, support: shelf, level: 1}   # not 'on': YAML reads it as true
      - {kind: mesh, path: meshes/jug.obj, scale: 0.001, mass: 0.3, label: jug}   # a team's own object
      - {kind: urdf, path: robots/box.urdf, label: box, friction: 0.8}
    distractors: {count: [0, 2], kinds: [apple, juice_box, sponge]}
    clutter: low                     # low | medium | high: free gap between objects
    particles: {count: 20, container: cup, radius: 0.006}
    target: bottle                   # what the oracle judges by default
    robot: table_stare               # a named pose or six joint values (rad)

A number where a range is expected means exactly that value.  A file
object's relative ``path`` is relative to the scene file (to the working
directory for a parsed mapping); see :mod:`.meshes`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from frida_bt.constants import NAMED_POSES
from frida_bt.errors import UsageError

from .objects import FILE_KINDS, LIBRARY, ObjectSpec, name_base, object_spec

SCENE_DIR = Path(__file__).with_name("scenes")
CLUTTER_GAP = {"low": 0.05, "medium": 0.03, "high": 0.012}
"""Free gap in metres kept between object footprints, by clutter level."""
DEFAULT_TABLE = {"centre": [0.0, -0.535], "size": [1.2, 0.83], "top_z": 0.0}
DEFAULT_AREA = {"x": [-0.22, 0.22], "y": [-0.58, -0.32]}
"""Where objects go by default: inside the xArm6's reach and the camera's view at table_stare."""
MAX_TRIES = 200
"""Samples per object before a layout attempt gives up."""
LAYOUT_ATTEMPTS = 10

_NO_ROOM = (
    "scene '{scene}': could not place '{name}' after {tries} tries (seed {seed}).\n"
    "You may be able to avoid this error by: 1. widening its x/y ranges or the scene's area; "
    "2. choosing a lower clutter level; 3. removing objects or distractors."
)


class LayoutError(UsageError):
    """A valid scene spec that cannot be laid out for one seed (no room left for an object).

    Benches count it as a skipped scene instead of stopping: other seeds of the same spec lay out.
    """


@dataclass(frozen=True)
class Placed:
    """One object of a layout: its name, library spec, and resting pose (centre, yaw)."""

    name: str
    spec: ObjectSpec
    position: tuple[float, float, float]
    yaw: float
    support: str = "table"


@dataclass(frozen=True)
class Layout:
    """An exact scene: furniture parameters, placed objects, particles, start joints."""

    name: str
    seed: int
    table: dict[str, Any]
    shelf: dict[str, Any] | None
    objects: tuple[Placed, ...]
    particles: dict[str, Any] | None
    robot: tuple[float, ...]
    target: str | None = None
    spec: dict[str, Any] = field(default_factory=dict, repr=False)


def scene_names() -> list[str]:
    """Return the names of the packaged scenes."""
    return sorted(p.stem for p in SCENE_DIR.glob("*.yaml"))


def load_spec(scene: str | dict[str, Any] | Path) -> dict[str, Any]:
    """Return a checked scene spec from a packaged name, a YAML path, or a mapping.

    Raises:
        UsageError: the name is unknown; SceneError (a UsageError): every problem of the spec,
            located (``file:line:col`` for a file).
    """
    from .scene_check import check_spec, read_spec

    if isinstance(scene, dict):
        spec = dict(scene)
        check_spec(spec)
        return spec
    path = Path(scene)
    if path.suffix not in (".yaml", ".yml") or not path.is_file():
        path = SCENE_DIR / f"{scene}.yaml"
        if not path.is_file():
            raise UsageError(f"unknown scene '{scene}'; known: {', '.join(scene_names())} (or a .yaml file path)")
    return read_spec(path)


def generate(scene: str | dict[str, Any] | Path, seed: int) -> Layout:
    """Return the layout of ``scene`` for ``seed``: the same seed gives the same layout."""
    spec = load_spec(scene)
    rng = np.random.default_rng(seed)
    table = {**DEFAULT_TABLE, **(spec.get("table") or {})}
    shelf = spec.get("shelf")
    gap = CLUTTER_GAP.get(str(spec.get("clutter", "low")))
    if gap is None:
        raise UsageError(f"scene '{spec.get('name')}': clutter must be one of {', '.join(CLUTTER_GAP)}")
    entries = [dict(e) for e in spec.get("objects") or []]
    entries += _distractors(spec.get("distractors"), rng)
    placed = _place_all(spec, entries, table, shelf, gap, rng, seed)
    return Layout(name=str(spec.get("name", "scene")), seed=seed, table=table, shelf=shelf,
                  objects=tuple(placed), particles=spec.get("particles"), robot=_robot(spec.get("robot")),
                  target=spec.get("target"), spec=spec)


def _place_all(spec: dict[str, Any], entries: list[dict[str, Any]], table: dict[str, Any],
               shelf: dict[str, Any] | None, gap: float, rng: np.random.Generator, seed: int) -> list[Placed]:
    # Sequential sampling can paint itself into a corner; start the whole layout
    # over a few times (still deterministic: the generator just moves on).
    for attempt in range(LAYOUT_ATTEMPTS):
        placed: list[Placed] = []
        used: dict[str, int] = {}
        try:
            for entry in entries:
                placed.append(_place(spec, entry, table, shelf, placed, used, gap, rng, seed))
            return placed
        except LayoutError:
            if attempt == LAYOUT_ATTEMPTS - 1:
                raise
    raise AssertionError("unreachable")


def _distractors(spec: dict[str, Any] | None, rng: np.random.Generator) -> list[dict[str, Any]]:
    if not spec:
        return []
    lo, hi = _range(spec.get("count", 0))
    count = int(rng.integers(int(lo), int(hi) + 1))
    kinds = list(spec.get("kinds") or ["apple", "juice_box", "sponge"])
    return [{"kind": kinds[int(rng.integers(len(kinds)))], "distractor": True} for _ in range(count)]


def _place(spec: dict[str, Any], entry: dict[str, Any], table: dict[str, Any], shelf: dict[str, Any] | None,
           placed: list[Placed], used: dict[str, int], gap: float, rng: np.random.Generator, seed: int) -> Placed:
    kind = entry.get("kind")
    if kind not in LIBRARY and kind not in FILE_KINDS:
        raise UsageError(f"scene '{spec.get('name')}': unknown object kind '{kind}'; known: {', '.join(LIBRARY)}")
    obj = object_spec(entry)
    name = str(entry.get("name") or _unique(name_base(entry), used))
    support, base_z, area = _support(spec, entry, table, shelf)
    xr, yr = _range(entry.get("x", area["x"])), _range(entry.get("y", area["y"]))
    yaw_r = _range(entry.get("yaw", [0.0, 2.0 * math.pi]))
    radius = footprint_radius(obj)
    for _ in range(MAX_TRIES):
        x, y = float(rng.uniform(*xr)), float(rng.uniform(*yr))
        yaw = float(rng.uniform(*yaw_r))
        if all(math.dist((x, y), o.position[:2]) >= radius + footprint_radius(o.spec) + gap
               for o in placed if o.support == support):
            return Placed(name, obj, (x, y, base_z + obj.height / 2), yaw, support)
    raise LayoutError(_NO_ROOM.format(scene=spec.get("name"), name=name, tries=MAX_TRIES * LAYOUT_ATTEMPTS, seed=seed))


def _support(spec: dict[str, Any], entry: dict[str, Any], table: dict[str, Any],
             shelf: dict[str, Any] | None) -> tuple[str, float, dict[str, Any]]:
    if entry.get("support", "table") == "table":
        return "table", float(table["top_z"]), {**DEFAULT_AREA, **(spec.get("area") or {})}
    if not shelf:
        raise UsageError(f"scene '{spec.get('name')}': object '{entry.get('kind')}' is on a shelf, but there is none")
    level = int(entry.get("level", 0))
    (cx, cy), (sx, sy) = shelf["centre"], shelf["size"]
    area = {"x": [cx - sx / 2 + 0.07, cx + sx / 2 - 0.07], "y": [cy - 0.02, cy + sy / 2 - 0.06]}
    return f"shelf:{level}", float(shelf["levels"][level]), area


def _robot(value: Any) -> tuple[float, ...]:
    if value is None:
        return NAMED_POSES["table_stare"]
    if isinstance(value, str):
        if value not in NAMED_POSES:
            raise UsageError(f"unknown named pose '{value}'; known: {', '.join(NAMED_POSES)}")
        return NAMED_POSES[value]
    return tuple(float(v) for v in value)


def _range(value: Any) -> tuple[float, float]:
    if isinstance(value, (int, float)):
        return float(value), float(value)
    lo, hi = value
    return float(lo), float(hi)


def _unique(kind: str, used: dict[str, int]) -> str:
    used[kind] = used.get(kind, 0) + 1
    return kind if used[kind] == 1 else f"{kind}_{used[kind]}"


def footprint_radius(spec: ObjectSpec) -> float:
    """Return the radius in metres of the circle that covers the object's footprint on its support."""
    if spec.shape == "box":
        return 0.5 * math.hypot(spec.dimensions[0], spec.dimensions[1])
    extra = 0.036 if spec.kind == "mug" else 0.0  # the handle sticks out
    return spec.dimensions[0] + extra
