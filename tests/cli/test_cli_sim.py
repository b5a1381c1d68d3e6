"""The CLI on the real simulation: stdout stays pure JSON even with C libraries printing."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from frida_bt.backends import sim_available

pytestmark = [pytest.mark.sim, pytest.mark.skipif(not sim_available(), reason="the sim backend is not there yet")]

EXE = Path(sys.executable).with_name("frida-bt")


def test_scene_describes_objects(repo_root: Path, tmp_path: Path) -> None:
    png = tmp_path / "scene.png"
    done = subprocess.run([str(EXE), "scene", "default", "--seed", "3", "--snapshot", str(png), "--json", "-"],
                          cwd=repo_root, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    data = json.loads(done.stdout)  # pybullet's banner went to stderr, not here
    assert data["scene"] == "default" and data["seed"] == 3 and "bottle" in data["objects"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = subprocess.run([str(EXE), "scene", "nosuch"], cwd=repo_root, capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "unknown scene 'nosuch'" in bad.stderr
