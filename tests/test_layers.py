"""The one-way import rule and the light import of the tree tools, checked on the source."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "frida_bt"
CONCRETE = ("frida_bt.backends.sim", "frida_bt.backends.perception", "frida_bt.backends.grasping",
            "frida_bt.backends.motion", "frida_bt.backends.fake")
UPPER = ("frida_bt.runtime", "frida_bt.cli", "frida_bt.trees", "frida_bt.behaviours", "frida_bt.bench")


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def _offenders(folder: str, forbidden: tuple[str, ...]) -> dict[str, list[str]]:
    found = {}
    for path in sorted((PACKAGE / folder).rglob("*.py")):
        bad = sorted(n for n in _imports(path) if n.startswith(forbidden))
        if bad:
            found[str(path.relative_to(PACKAGE))] = bad
    return found


def test_behaviours_never_import_a_concrete_backend() -> None:
    assert _offenders("behaviours", CONCRETE) == {}


def test_backends_never_import_the_layers_above_them() -> None:
    assert _offenders("backends", UPPER) == {}


def test_validate_and_render_need_no_heavy_library() -> None:
    code = ("import sys\n"
            "from frida_bt.trees import validate_file\n"
            "from frida_bt.trees.render import render\n"
            "assert validate_file('trees/manipulation.yaml') == []\n"
            "render('trees/pick.yaml', 'mermaid')\n"
            "print(sorted(m for m in ('numpy', 'pybullet', 'open3d', 'pinocchio', 'coal', 'ompl', 'rerun')"
            " if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PACKAGE.parent)
    assert out.stdout.strip() == "[]"
