"""Check a scene spec before anything is built: every problem with ``file:line:col`` and a hint.

A scene file is read as plain YAML (no tags beyond the core ones) with a source
mark on every value, then checked for what the layout generator and the world
would otherwise turn into a traceback or a silently wrong scene: wrong types,
numbers that are not finite, unknown kinds and shelf levels, objects off their
support or inside FRIDA's base, two objects with one name, and objects made
from files (``kind: mesh`` or ``urdf``) whose file is missing, unreadable,
without volume or too large for the table area.  Only PyYAML, the object
library and (for file objects) numpy are needed, so scenes are checked without
pybullet.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from frida_bt.constants import NAMED_POSES
from frida_bt.errors import Problem, SourceMark, UsageError
from frida_bt.registry import suggest

from .objects import FILE_KINDS, LIBRARY, ObjectSpec, name_base, object_spec

TOP_KEYS = ("name", "description", "table", "shelf", "area", "objects", "distractors", "clutter", "particles",
            "target", "robot")
FILE_KEYS = ("path", "scale", "mass", "friction", "label")
"""Keys only an object made from a file (kind mesh or urdf) takes."""
OBJECT_KEYS = ("kind", "name", "x", "y", "yaw", "support", "level", "distractor", *FILE_KEYS)
CLUTTER_LEVELS = ("low", "medium", "high")
ROBOT_KEEP_OUT = (-0.17, 0.17, -0.12, 0.30)
"""x0, x1, y0, y1 in link_base, metres: FRIDA's base column (0.30 x 0.36 m, centred 0.10 m behind
the arm, furniture.py) and the arm's own link_base, with 2 cm to spare.  No object can stand there."""
_CORE_TAGS = frozenset(f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null", "seq", "map"))

Path_ = tuple[Any, ...]


class SceneError(UsageError):
    """A scene spec with one or more problems, all listed with their place."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = problems
        super().__init__("\n".join(str(p) for p in problems))


def read_spec(path: Path) -> dict[str, Any]:
    """Read and check the scene file at ``path``; SceneError with every problem found."""
    file = str(path)
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SceneError([Problem(_mark_at(file, raw, e.start), "not UTF-8 text", "a scene file is YAML text")]) from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
        problem = getattr(e, "problem", None) or str(e)
        context = getattr(e, "context_mark", None)
        hint = (f"{getattr(e, 'context', '')} that starts at {_yaml_mark(file, context)}".strip() if context
                else "check the brackets, quotes and indentation here")
        raise SceneError([Problem(_yaml_mark(file, mark), f"not valid YAML: {problem}", hint)]) from None
    if node is None or not isinstance(node, yaml.MappingNode):
        raise SceneError([Problem(_yaml_mark(file, node.start_mark if node else None),
                                  "a scene file must hold a YAML mapping", "start with 'name: ...' and 'objects:'")])
    marks: dict[Path_, SourceMark] = {}
    tags = _collect(file, node, (), marks, set())
    if tags:
        raise SceneError(tags)
    spec = yaml.safe_load(text)
    spec.setdefault("name", path.stem)
    _resolve_paths(spec, path.parent)
    check_spec(spec, lambda at: _nearest(marks, at, file))
    return spec


def _resolve_paths(spec: dict[str, Any], base: Path) -> None:
    """Make file objects' relative paths relative to the scene file's directory."""
    objects = spec.get("objects")
    for entry in objects if isinstance(objects, list) else []:
        if isinstance(entry, dict) and isinstance(entry.get("path"), str) and not Path(entry["path"]).is_absolute():
            entry["path"] = str(base / entry["path"])


def check_spec(spec: dict[str, Any], where: Callable[[Path_], SourceMark] | None = None) -> None:
    """Check a parsed scene ``spec``; ``where`` maps a key path to its place (default: the scene's name)."""
    locate = where or (lambda _at: SourceMark(f"scene '{spec.get('name', '?')}'"))
    problems: list[Problem] = []

    def bad(at: Path_, message: str, hint: str = "") -> None:
        problems.append(Problem(locate(at), message, hint))

    _check_keys(spec, (), TOP_KEYS, bad)
    table = _check_table(spec, bad)
    shelf = _check_shelf(spec.get("shelf"), bad)
    area = spec.get("area")
    if area is not None:
        if isinstance(area, dict):
            for axis in ("x", "y"):
                if axis in area:
                    _range_of(area[axis], ("area", axis), bad)
        else:
            bad(("area",), "area must be a mapping", "area: {x: [-0.22, 0.22], y: [-0.58, -0.32]}")
    _check_objects(spec.get("objects"), table, shelf, area, bad)
    _check_distractors(spec.get("distractors"), bad)
    clutter = spec.get("clutter", "low")
    if clutter not in CLUTTER_LEVELS:
        bad(("clutter",), f"unknown clutter level {clutter!r}", f"one of {', '.join(CLUTTER_LEVELS)}")
    _check_robot(spec.get("robot"), bad)
    if problems:
        raise SceneError(sorted(problems, key=lambda p: (p.mark.line, p.mark.column)))


Bad = Callable[..., None]


def _check_keys(mapping: dict[str, Any], at: Path_, known: tuple[str, ...], bad: Bad) -> None:
    for key in mapping:
        if key not in known:
            hint = suggest(str(key), list(known))
            bad((*at, key), f"unknown key {key!r}", hint or f"known: {', '.join(known)}")


def _number(value: Any, at: Path_, bad: Bad, what: str = "a number") -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        bad(at, f"expected {what}, got {value!r}", "write a plain number such as 0.1")
        return None
    if not math.isfinite(value):
        bad(at, f"expected a finite number, got {value!r}", "nan and inf are not positions")
        return None
    return float(value)


def _pair(value: Any, at: Path_, bad: Bad, what: str) -> tuple[float, float] | None:
    if not isinstance(value, list) or len(value) != 2:
        bad(at, f"expected {what} as two numbers [a, b], got {value!r}")
        return None
    a, b = (_number(v, (*at, i), bad) for i, v in enumerate(value))
    return None if a is None or b is None else (a, b)


def _range_of(value: Any, at: Path_, bad: Bad) -> tuple[float, float] | None:
    """A number (exactly that value) or [lo, hi]."""
    if isinstance(value, list):
        pair = _pair(value, at, bad, "a range")
        if pair is not None and pair[0] > pair[1]:
            bad(at, f"range {value!r} is empty (low > high)", "write [low, high]")
            return None
        return pair
    v = _number(value, at, bad, "a number or a range [low, high]")
    return None if v is None else (v, v)


def _check_table(spec: dict[str, Any], bad: Bad) -> dict[str, Any] | None:
    table = spec.get("table")
    if table is None:
        return {"centre": (0.0, -0.535), "size": (1.2, 0.83)}
    if not isinstance(table, dict):
        bad(("table",), "table must be a mapping", "table: {centre: [0.0, -0.535], size: [1.2, 0.83], top_z: 0.0}")
        return None
    _check_keys(table, ("table",), ("centre", "size", "top_z"), bad)
    centre = _pair(table.get("centre", [0.0, -0.535]), ("table", "centre"), bad, "the centre")
    size = _pair(table.get("size", [1.2, 0.83]), ("table", "size"), bad, "the size")
    if "top_z" in table:
        _number(table["top_z"], ("table", "top_z"), bad)
    if size is not None and min(size) <= 0:
        bad(("table", "size"), "table sizes must be positive")
        return None
    return None if centre is None or size is None else {"centre": centre, "size": size}


def _check_shelf(shelf: Any, bad: Bad) -> dict[str, Any] | None:
    if shelf is None:
        return None
    if not isinstance(shelf, dict):
        bad(("shelf",), "shelf must be a mapping or null", "shelf: {centre, size, levels, height}")
        return None
    _check_keys(shelf, ("shelf",), ("centre", "size", "levels", "height"), bad)
    centre = _pair(shelf.get("centre"), ("shelf", "centre"), bad, "the centre")
    size = _pair(shelf.get("size"), ("shelf", "size"), bad, "the size")
    levels = shelf.get("levels")
    if not isinstance(levels, list) or not levels:
        bad(("shelf", "levels"), "shelf levels must be a list of board heights", "levels: [0.02, 0.42, 0.80]")
        levels = None
    elif any(_number(v, ("shelf", "levels", i), bad) is None for i, v in enumerate(levels)):
        levels = None
    if centre is None or size is None or levels is None:
        return None
    return {"centre": centre, "size": size, "levels": levels}


def _check_objects(objects: Any, table: dict[str, Any] | None, shelf: dict[str, Any] | None,
                   spec_area: Any, bad: Bad) -> None:
    if objects is None:
        return
    if not isinstance(objects, list):
        bad(("objects",), f"objects must be a list, got {objects!r}", "objects:\n      - {kind: bottle}")
        return
    names: dict[str, Path_] = {}
    counts: dict[str, int] = {}
    for i, entry in enumerate(objects):
        at = ("objects", i)
        if not isinstance(entry, dict):
            bad(at, f"an object must be a mapping, got {entry!r}", "- {kind: bottle, x: 0.1, y: -0.45}")
            continue
        _check_keys(entry, at, OBJECT_KEYS, bad)
        kind = entry.get("kind")
        if not isinstance(kind, str) or (kind not in LIBRARY and kind not in FILE_KINDS):  # a list is unhashable
            hint = suggest(str(kind), [*LIBRARY, *FILE_KINDS])
            bad((*at, "kind"), f"unknown object kind {kind!r}",
                hint or f"known: {', '.join(LIBRARY)}, or mesh / urdf for a file")
            continue
        obj = _check_file_object(entry, at, bad) if kind in FILE_KINDS else _library_object(entry, at, bad)
        if obj is None:
            continue
        name = entry.get("name") or _auto_name(name_base(entry), counts)
        if str(name) in names:
            bad((*at, "name") if "name" in entry else at, f"two objects are named '{name}'",
                "give each object its own name: one of them would replace the other")
        names[str(name)] = at
        _check_place(entry, at, str(name), obj, table, shelf, spec_area, bad)


def _library_object(entry: dict[str, Any], at: Path_, bad: Bad) -> ObjectSpec | None:
    extra = [k for k in FILE_KEYS if k in entry]
    for key in extra:
        bad((*at, key), f"only an object made from a file takes {key!r}",
            f"kind mesh or urdf with a path; '{entry['kind']}' is a library object")
    return None if extra else LIBRARY[entry["kind"]]


def _check_file_object(entry: dict[str, Any], at: Path_, bad: Bad) -> ObjectSpec | None:
    """Check a mesh or URDF object's keys and read its file; its spec, or None after reporting why not."""
    from .meshes import MeshError

    kind, path = entry["kind"], entry.get("path")
    hint = ("kind: mesh, path: cup.obj, scale: 0.001, mass: 0.2, label: cup" if kind == "mesh"
            else "kind: urdf, path: cup.urdf, label: cup")
    if not isinstance(path, str) or not path:
        bad(at if "path" not in entry else (*at, "path"), f"a {kind} object needs a path to its file", hint)
        return None
    ok = _check_scale(entry, at, kind, bad)
    for key in ("mass", "friction"):
        if key in entry:
            value = _number(entry[key], (*at, key), bad)
            if value is not None and (value <= 0 if key == "mass" else value < 0):
                bad((*at, key), f"{key} must be {'positive' if key == 'mass' else 'zero or more'}, got {value:g}",
                    "mass in kg (0.2 for a cup)" if key == "mass" else "friction 1.0 holds in the fingers")
                ok = False
            ok = ok and value is not None
    if "label" in entry and (not isinstance(entry["label"], str) or not entry["label"]):
        bad((*at, "label"), f"label must be a name, got {entry['label']!r}", "the label the detector reports it by")
        ok = False
    file = Path(path)
    want = ".obj" if kind == "mesh" else ".urdf"
    if not file.is_file():
        bad((*at, "path"), f"no such file: {path}", "a relative path is relative to the scene file")
        return None
    if file.suffix.lower() != want:
        bad((*at, "path"), f"a {kind} object is read from a {want} file, got {file.name}",
            "convert the mesh to Wavefront OBJ" if kind == "mesh" else "or use kind: mesh for an .obj")
        return None
    if not ok:
        return None
    try:
        return object_spec(entry)
    except MeshError as e:
        bad((*at, "path"), str(e), "export the mesh again as a closed triangle mesh in metres (or give a scale)")
        return None


def _check_scale(entry: dict[str, Any], at: Path_, kind: str, bad: Bad) -> bool:
    if "scale" not in entry:
        return True
    value, where = entry["scale"], (*at, "scale")
    values = value if isinstance(value, list) and kind == "mesh" and len(value) == 3 else [value]
    numbers = [_number(v, where, bad, "a scale factor") for v in values]
    positive = [n for n in numbers if n is not None]
    if len(positive) < len(numbers):
        return False
    if any(n <= 0 for n in positive):
        bad(where, f"scale must be positive, got {value!r}", "1.0 for a mesh in metres, 0.001 for millimetres")
        return False
    return True


def _auto_name(kind: str, counts: dict[str, int]) -> str:
    # The layout generator's own naming: bottle, bottle_2, ...
    counts[kind] = counts.get(kind, 0) + 1
    return kind if counts[kind] == 1 else f"{kind}_{counts[kind]}"


def _check_place(entry: dict[str, Any], at: Path_, name: str, obj: ObjectSpec, table: dict[str, Any] | None,
                 shelf: dict[str, Any] | None, spec_area: Any, bad: Bad) -> None:
    support = entry.get("support", "table")
    ranges = {axis: _range_of(entry[axis], (*at, axis), bad) for axis in ("x", "y", "yaw") if axis in entry}
    if support == "table" and obj.source is not None and not _fits_area(obj, table, spec_area):
        area = _area_ranges(spec_area)
        bad(at, f"'{name}' is too large for the table area: {2 * _footprint(obj):.3g} m across its footprint",
            f"objects stand with their centre in x {area['x'][0]:g}..{area['x'][1]:g},"
            f" y {area['y'][0]:g}..{area['y'][1]:g}; scale it down (a mesh in millimetres wants scale: 0.001)")
        return
    if support == "table":
        bounds = table
    elif support == "shelf":
        bounds = shelf
        if shelf is None:
            bad((*at, "support"), f"'{name}' stands on a shelf, but the scene has none", "add a shelf: mapping")
            return
        level = entry.get("level", 0)
        if isinstance(level, bool) or not isinstance(level, int) or not 0 <= level < len(shelf["levels"]):
            bad((*at, "level"), f"shelf level {level!r} does not exist",
                f"the shelf has levels 0..{len(shelf['levels']) - 1}")
    else:
        bad((*at, "support"), f"unknown support {support!r}", "table or shelf")
        return
    x, y = ranges.get("x"), ranges.get("y")
    if bounds is None or x is None or y is None:
        return
    (cx, cy), (sx, sy) = bounds["centre"], bounds["size"]
    radius = _footprint(obj)
    for px in x:
        for py in y:
            if ROBOT_KEEP_OUT[0] <= px <= ROBOT_KEEP_OUT[1] and ROBOT_KEEP_OUT[2] <= py <= ROBOT_KEEP_OUT[3]:
                bad(at, f"'{name}' at ({px:g}, {py:g}) is inside FRIDA's base",
                    "objects stand on the table in front of the arm, at negative y")
                return
            if abs(px - cx) > sx / 2 - radius or abs(py - cy) > sy / 2 - radius:
                bad(at, f"'{name}' at ({px:g}, {py:g}) is off the {support}",
                    f"the {support} spans x {cx - sx / 2:g}..{cx + sx / 2:g}, y {cy - sy / 2:g}..{cy + sy / 2:g}"
                    f" and the object needs {radius:.3g} m around its centre")
                return


def _footprint(obj: ObjectSpec) -> float:
    from .scenes import footprint_radius

    return footprint_radius(obj)


def _fits_area(obj: ObjectSpec, table: dict[str, Any] | None, spec_area: Any) -> bool:
    """Whether the object fits on the table centred in the area, and is no wider than the area's longer side."""
    area = _area_ranges(spec_area)
    diameter = 2 * _footprint(obj)
    if diameter > max(hi - lo for lo, hi in area.values()):
        return False
    if table is None:
        return True
    (cx, cy), (sx, sy) = table["centre"], table["size"]
    ax, ay = (sum(area["x"]) / 2, sum(area["y"]) / 2)
    return abs(ax - cx) <= sx / 2 - diameter / 2 and abs(ay - cy) <= sy / 2 - diameter / 2


def _area_ranges(area: Any) -> dict[str, tuple[float, float]]:
    from .scenes import DEFAULT_AREA

    out = {}
    for axis in ("x", "y"):
        value = area.get(axis) if isinstance(area, dict) else None
        ok = isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) for v in value)
        lo, hi = value if ok else DEFAULT_AREA[axis]
        out[axis] = (float(lo), float(hi))
    return out


def _check_distractors(value: Any, bad: Bad) -> None:
    if value is None:
        return
    if not isinstance(value, dict):
        bad(("distractors",), "distractors must be a mapping", "distractors: {count: [0, 2], kinds: [apple]}")
        return
    _check_keys(value, ("distractors",), ("count", "kinds"), bad)
    count = _range_of(value.get("count", 0), ("distractors", "count"), bad)
    if count is not None and (count[0] < 0 or count[1] > 50 or any(c != int(c) for c in count)):
        bad(("distractors", "count"), f"distractor count {value.get('count')!r} is not a whole number in 0..50")
    kinds = value.get("kinds", [])
    if not isinstance(kinds, list):
        bad(("distractors", "kinds"), "distractor kinds must be a list")
        return
    for i, kind in enumerate(kinds):
        if kind not in LIBRARY:
            hint = suggest(str(kind), list(LIBRARY))
            bad(("distractors", "kinds", i), f"unknown object kind {kind!r}", hint or f"known: {', '.join(LIBRARY)}")


def _check_robot(value: Any, bad: Bad) -> None:
    if value is None:
        return
    if isinstance(value, str):
        if value not in NAMED_POSES:
            hint = suggest(value, list(NAMED_POSES))
            bad(("robot",), f"unknown named pose '{value}'", hint or f"known: {', '.join(NAMED_POSES)}")
        return
    if not isinstance(value, list) or len(value) != 6:
        bad(("robot",), f"robot must be a named pose or six joint values, got {value!r}",
            f"a name ({', '.join(NAMED_POSES)}) or [j1, j2, j3, j4, j5, j6] in radians")
        return
    for i, v in enumerate(value):
        _number(v, ("robot", i), bad)


# --------------------------------------------------------------------------- marks


def _collect(file: str, node: Any, at: Path_, marks: dict[Path_, SourceMark], seen: set[int]) -> list[Problem]:
    """Record the mark of every value by its key path; return a problem for every non-core tag or alias."""
    marks[at] = _yaml_mark(file, node.start_mark)
    if id(node) in seen:  # an alias: it can build a cyclic or exponentially large document
        return [Problem(marks[at], "YAML aliases are not allowed", "write the value out; a scene file is plain data")]
    seen.add(id(node))
    if node.tag not in _CORE_TAGS:
        tag = node.tag.replace("tag:yaml.org,2002:", "!!")
        return [Problem(marks[at], f"YAML tag '{tag}' is not allowed", "a scene file is plain data")]
    problems: list[Problem] = []
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            problems += _collect(file, key, (*at, "<key>"), marks, seen)
            problems += _collect(file, value, (*at, key.value), marks, seen)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            problems += _collect(file, item, (*at, i), marks, seen)
    return problems


def _nearest(marks: dict[Path_, SourceMark], at: Path_, file: str) -> SourceMark:
    while at and at not in marks:
        at = at[:-1]
    return marks.get(at, SourceMark(file))


def _yaml_mark(file: str, mark: Any) -> SourceMark:
    return SourceMark(file) if mark is None else SourceMark(file, mark.line + 1, mark.column + 1)


def _mark_at(file: str, raw: bytes, offset: int) -> SourceMark:
    before = raw[:offset]
    line = before.count(b"\n") + 1
    return SourceMark(file, line, offset - (before.rfind(b"\n") + 1) + 1)
