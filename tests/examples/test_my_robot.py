"""examples/my_robot as a user has it: a project outside this repo, on the installed frida_bt.

The project is copied to a temporary folder and its tests are run by a fresh pytest from
that folder's parent (``pytest my_robot/tests``), so nothing resolves against this
repo's root: its trees include the packaged ones by name (``frida:pick.yaml``), its
goldens sit beside its tests, and its host fetches once on the sim.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "my_robot"


@pytest.mark.sim
def test_my_robot_passes_its_own_tests_from_outside_the_repo(tmp_path: Path) -> None:
    project = tmp_path / "my_robot"
    shutil.copytree(EXAMPLE, project, ignore=shutil.ignore_patterns("__pycache__", ".pytest_cache"))
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST_", "PYTHONPATH"))}
    done = subprocess.run([sys.executable, "-m", "pytest", "my_robot/tests", "-q", "-p", "no:xdist"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    summary = done.stdout.strip().splitlines()[-1]
    assert " passed" in summary and "failed" not in summary and "skipped" not in summary, summary
    goldens = sorted(p.name for p in (EXAMPLE / "tests" / "__goldens__").iterdir())
    assert len(goldens) >= 5  # renders and traces of its own trees, compared (not rewritten) by the run
    for name in goldens:
        assert (project / "tests" / "__goldens__" / name).read_text() == \
            (EXAMPLE / "tests" / "__goldens__" / name).read_text()


def test_my_robot_trees_validate_from_another_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from frida_bt.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["validate", *(str(p) for p in sorted((EXAMPLE / "trees").glob("*.yaml")))]) == 0
