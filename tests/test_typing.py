"""The package says it is typed (PEP 561), and the strict type check covers the seams it promises."""

from __future__ import annotations

import importlib.resources
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_py_typed_is_a_file_of_the_package_and_of_its_package_data() -> None:
    assert importlib.resources.files("frida_bt").joinpath("py.typed").is_file()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in project["tool"]["setuptools"]["package-data"]["frida_bt"]


def test_mypy_is_strict_on_the_trees_the_behaviours_the_blackboard_and_the_backend_protocols() -> None:
    mypy = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]
    assert mypy["strict"] is True
    assert {"frida_bt/trees", "frida_bt/behaviours", "frida_bt/blackboard", "frida_bt/backends/base.py"} <= set(
        mypy["files"])
