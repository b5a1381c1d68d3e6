"""frida_interfaces conformance: every built .msg/.srv/.action against FRIDA's fields at the pinned commit.

The table (frida_interfaces_17dff8b6.txt) was written by tools/ros2_interface_table.py from home2's own
files at 17dff8b6 and reviewed. The wire contract is the order, names and types of the fields, the
constants and the defaults; each is checked both ways (nothing missing, nothing extra), on the generated
Python classes where ROS is installed, and on our .msg/.srv/.action sources everywhere.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import re
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
TABLE_FILE = HERE / "frida_interfaces_17dff8b6.txt"
PINNED = "17dff8b6dcc3503be35b084576823ac7262fb63b"
SOURCES = ROOT / "interfaces" / "frida_interfaces"
KINDS = {"msg": ("fields",), "srv": ("request", "response"), "action": ("goal", "result", "feedback")}
CLASS_OF_SECTION = {"request": "Request", "response": "Response", "goal": "Goal", "result": "Result",
                    "feedback": "Feedback"}
# .msg primitive names -> the IDL names rosidl's Python classes report.
IDL = {"bool": "boolean", "byte": "octet", "char": "uint8", "float32": "float", "float64": "double"}

Row = tuple[str, str, str]  # (name, type, value)


def _load_tool():
    spec = importlib.util.spec_from_file_location("ros2_interface_table", ROOT / "tools" / "ros2_interface_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def read_table() -> dict[str, dict[str, list[Row]]]:
    """{type name: {section: [(name, type, value), ...] in file order}} from the checked-in table."""
    out: dict[str, dict[str, list[Row]]] = {}
    for line in TABLE_FILE.read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        key, name, type_, *value = line.split()
        type_name, section = key.split(".")
        out.setdefault(type_name, {}).setdefault(section, []).append((name, type_, " ".join(value)))
    return out


TABLE = read_table()


def kind_of(type_name: str) -> str:
    return next(kind for kind in KINDS if (SOURCES / kind / f"{type_name}.{kind}").exists())


def idl_type(msg_type: str) -> str:
    """``float64[]`` -> ``sequence<double>``, ``int8[3]`` -> ``int8[3]``, ``string<=5`` -> ``string<5>``."""
    match = re.fullmatch(r"([^\[]+)(\[(<=)?(\d*)\])?", msg_type)
    assert match, msg_type
    base, array, bounded, size = match.groups()
    base = re.sub(r"^(w?string)<=(\d+)$", r"\1<\2>", IDL.get(base, base))
    if array is None:
        return base
    if bounded:
        return f"sequence<{base}, {size}>"
    return f"{base}[{size}]" if size else f"sequence<{base}>"


def test_table_names_the_pinned_commit():
    assert PINNED in TABLE_FILE.read_text().splitlines()[0]


def test_table_covers_what_manipulation_uses():
    wanted = {"ManipulationAction", "PickMotion", "PlaceMotion", "PourMotion", "MoveToPose", "MoveJoints",
              "GoToHand", "GraspDetection", "HeatmapPlace", "PickPerceptionService", "PlacePerceptionService",
              "EstimateFlatGrasp", "FixedDistanceMove", "AddCollisionObjects", "RemoveCollisionObject",
              "AttachCollisionObject", "GetCollisionObjects", "GetJoints", "DetectionHandler", "PickParams",
              "PlaceParams", "PourParams", "PickResult", "ManipulationTask", "Constraint", "CollisionObject",
              "GripperGraspState", "ObjectDetection", "ObjectDetectionArray"}
    # GetJoints' request is empty, so it has table lines only for its response.
    assert wanted <= set(TABLE)


def test_every_frida_type_a_definition_uses_is_defined_here():
    used = {type_.split("[")[0].split("/")[1] for sections in TABLE.values() for rows in sections.values()
            for _, type_, _ in rows if type_.startswith("frida_interfaces/")}
    assert used <= set(TABLE)


def test_sources_match_the_table_both_ways():
    """Our .msg/.srv/.action files, parsed, give exactly the table (runs without ROS)."""
    tool = _load_tool()
    ours: dict[str, dict[str, list[Row]]] = {}
    for kind in KINDS:
        for path in sorted((SOURCES / kind).glob(f"*.{kind}")):
            for section, name, type_, value in tool.parse_definition(path.read_text(), kind):
                ours.setdefault(path.stem, {}).setdefault(section, []).append((name, type_, value))
    assert ours == TABLE


# ---------------------------------------------------------------- the built package (needs ROS)


def _classes(type_name: str) -> dict[str, type]:
    """{section: generated class} of one type, e.g. {'goal': ManipulationAction.Goal, ...}."""
    kind = kind_of(type_name)
    top = getattr(importlib.import_module(f"frida_interfaces.{kind}"), type_name)
    if kind == "msg":
        return {"fields": top, "constant": top}
    return {section: getattr(top, CLASS_OF_SECTION[section]) for section in KINDS[kind]}


def _zero(value: object) -> bool:
    if isinstance(value, bool | int | float):
        return value == 0
    if isinstance(value, str):
        return value == ""
    try:
        return len(value) == 0  # sequences: lists, array.array, numpy arrays
    except TypeError:
        return True  # a nested message: its own fields are checked under its own name


@pytest.fixture(scope="module")
def built():
    pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not installed; `make ros2` installs it")
    return pytest.importorskip("frida_interfaces.action",
                               reason="frida_interfaces is not built; `make ros2` builds it")


@pytest.mark.ros
def test_built_package_has_exactly_the_tables_types(built):
    found = set()
    for kind in KINDS:
        module = importlib.import_module(f"frida_interfaces.{kind}")
        # Service and action modules also export their parts (DetectionHandler_Request, ..._SendGoal, ...).
        found |= {name for name in dir(module) if "_" not in name and isinstance(getattr(module, name), type)}
    assert found == set(TABLE)


@pytest.mark.ros
@pytest.mark.parametrize("type_name", sorted(TABLE))
def test_built_fields_match_the_table(built, type_name):
    kind = kind_of(type_name)
    classes = _classes(type_name)
    for section in KINDS[kind]:
        cls = classes[section]
        rows = TABLE[type_name].get(section, [])
        expected = [(name, idl_type(type_)) for name, type_, _ in rows]
        assert list(cls.get_fields_and_field_types().items()) == expected, f"{type_name}.{section}"
        assert len(cls.SLOT_TYPES) == len(rows), f"{type_name}.{section}"
        instance = cls()
        for name, _, value in rows:
            got = getattr(instance, name)
            if value:
                assert math.isclose(float(got), float(value), rel_tol=1e-6), f"{type_name}.{section}.{name} default"
            else:
                assert _zero(got), f"{type_name}.{section}.{name} has default {got!r}; the table gives none"


@pytest.mark.ros
@pytest.mark.parametrize("type_name", sorted(name for name in TABLE if kind_of(name) == "msg"))
def test_built_constants_match_the_table(built, type_name):
    cls = _classes(type_name)["constant"]
    meta = type(cls)
    constants = getattr(meta, f"_{meta.__name__}__constants")
    expected = {name: int(value) for name, _, value in TABLE[type_name].get("constant", [])}
    assert constants == expected
    for name, value in expected.items():
        assert getattr(cls, name) == value


@pytest.mark.ros
def test_manipulation_task_codes_are_frida_s(built):
    from frida_interfaces.msg import ManipulationTask

    assert (ManipulationTask.PICK, ManipulationTask.PICK_CLOSEST, ManipulationTask.PLACE, ManipulationTask.POUR) == (
        0, 1, 2, 3)
