"""bench TREE --ray: the same JSON and per-seed lines as the local pool, a progress bar, no process left
behind, and located refusals where Ray is absent, unreachable or given a param for an address."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from frida_bt.bench._runner import INSTALL_RAY, LOOPBACK_ONLY_ENV
from frida_bt.cli import main

ROOT = Path(__file__).resolve().parents[2]
PICK = ROOT / "trees" / "pick.yaml"
TIMINGS = {"wall_s", "phase_p50_ms", "phase_p95_ms", "run_wall_p50_s", "compute_p50_ms", "compute_p95_ms",
           "compute_per_attempt_p50_ms", "sim_per_wall", "ray"}
"""What may differ between the same bench run here and on Ray: how long it took, and where it ran."""
RUN_TIMINGS = {"wall_s", "compute_ms"}

try:
    import ray  # noqa: F401
except ImportError:
    ray = None
needs_ray = pytest.mark.skipif(ray is None, reason=f"the cluster extra: {INSTALL_RAY}")


def _processes_mentioning(text: str) -> list[int]:
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            if text.encode() in cmdline.read_bytes():
                found.append(int(cmdline.parent.name))
        except OSError:  # ended while we looked
            pass
    return found


def _bench(tmp: Path, name: str, *args: str, timeout: float = 600) -> tuple[dict, list[dict], str]:
    """Run the bench CLI in a child process; return its JSON line, its --runs-out lines and its stderr."""
    runs = tmp / f"{name}.jsonl"
    env = {**os.environ, "RAY_TMPDIR": str(tmp)}  # every Ray process names its folder, tmp/ray
    done = subprocess.run([sys.executable, "-m", "frida_bt.cli", "bench", *args, "--runs-out", str(runs),
                           "--json", "-"], capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout), [json.loads(line) for line in runs.read_text().splitlines()], done.stderr


def _run_line(run: dict, messages: bool) -> dict:
    out = {k: v for k, v in run.items() if k not in RUN_TIMINGS}
    if not messages and out.get("failure"):
        out["failure"] = {k: v for k, v in out["failure"].items() if k != "message"}
    return out


def _same_bench(local: tuple[dict, list[dict], str], on_ray: tuple[dict, list[dict], str], scenes: int,
                messages: bool = True) -> None:
    """Assert the same bench line and per-run lines; ``messages=False`` leaves failure messages out:
    a NO_GRASP's message counts the samples the grasp search drew within its wall-time budget."""
    (a, a_runs, a_err), (b, b_runs, b_err) = local, on_ray
    assert b["ray"] == "local" and "ray" not in a
    assert {k: v for k, v in a.items() if k not in TIMINGS} == {k: v for k, v in b.items() if k not in TIMINGS}
    assert [_run_line(r, messages) for r in a_runs] == [_run_line(r, messages) for r in b_runs]
    assert len(b_runs) == scenes
    for err in (a_err, b_err):  # the progress bar ran to the end on Ray as here
        assert f"x{scenes}" in err and "100%" in err


@pytest.fixture
def short_tmp() -> Path:
    # Ray's unix sockets live under RAY_TMPDIR, and a socket path may not pass 107 bytes.
    with tempfile.TemporaryDirectory(prefix="frt") as d:
        yield Path(d)


@needs_ray
def test_a_ray_bench_equals_the_local_pool_and_leaves_no_process(short_tmp: Path) -> None:
    args = (str(PICK), "object=bottle", "--scenes", "3", "--seed", "4", "--backend", "fake",
            "--inject", "close=slip*3,ok", "--workers", "2")
    local = _bench(short_tmp, "local", *args)
    on_ray = _bench(short_tmp, "ray", *args, "--ray")
    _same_bench(local, on_ray, 3)
    assert [r["seed"] for r in on_ray[1]] == [4, 5, 6] and on_ray[0]["attempts_mean"] == 4.0
    assert any((short_tmp / "ray").glob("session_*")), "the bench's Ray did not run under RAY_TMPDIR"
    assert _processes_mentioning(str(short_tmp / "ray")) == []  # the bench shut its Ray down, every process


@needs_ray
@pytest.mark.slow
@pytest.mark.sim
def test_a_two_scene_sim_bench_on_ray_equals_the_local_pool(short_tmp: Path) -> None:
    args = (str(PICK), "object=bottle", "--scenes", "2", "--seed", "0", "--backend", "sim", "--workers", "2")
    _same_bench(_bench(short_tmp, "local", *args), _bench(short_tmp, "ray", *args, "--ray"), 2, messages=False)
    assert _processes_mentioning(str(short_tmp / "ray")) == []


@needs_ray
@needs_ray
@pytest.mark.slow
@pytest.mark.sim
def test_an_object_set_bench_on_ray_equals_the_local_pool(short_tmp: Path) -> None:
    args = (str(PICK), "--objects", "pybullet_data:random_urdfs/00[01]/*.urdf", "--scenes-per-object", "2",
            "--seed", "0", "--backend", "sim", "--workers", "2")
    _same_bench(_bench(short_tmp, "local", *args), _bench(short_tmp, "ray", *args, "--ray"), 4, messages=False)


def test_without_ray_the_bench_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError, as where it is absent
    monkeypatch.setenv(LOOPBACK_ONLY_ENV, "0")
    assert main(["bench", str(PICK), "object=bottle", "--scenes", "1", "--backend", "fake", "--ray"]) == 2
    err = capsys.readouterr().err
    assert f"error: --ray: Ray is not installed; install it with: {INSTALL_RAY}" in err
    assert "Traceback" not in err


@pytest.mark.parametrize(("flags", "says"), [
    (["--ray", "object=bottle"], "--ray object=bottle: that is a tree param, not a Ray address"),
    pytest.param(["--ray", "127.0.0.1:1"], "--ray 127.0.0.1:1: no Ray cluster answers there", marks=needs_ray),
    (["--backend", "ros2", "--ray"], "--ray runs the scenes in Ray workers; --backend ros2"),
])
def test_a_bad_ray_flag_is_refused_before_any_run(flags: list[str], says: str,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    backend = [] if "--backend" in flags else ["--backend", "fake"]
    assert main(["bench", str(PICK), "--scenes", "1", *backend, *flags]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err


def test_ray_without_an_address_or_with_an_empty_one_is_a_ray_of_its_own() -> None:
    import argparse

    from frida_bt.bench._runner import LOCAL_RAY, add_arguments

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    assert [parser.parse_args(a).ray for a in ([], ["--ray"], ["--ray="], ["--ray=head:6379"])] == [
        None, LOCAL_RAY, LOCAL_RAY, "head:6379"]
