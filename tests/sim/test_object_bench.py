"""The object-set bench: one scene per object file, objects the gripper cannot span counted apart, bad files
named apart, and per-object and pooled success."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from frida_bt.backends.sim import meshes
from frida_bt.bench import main as bench_main
from frida_bt.bench.objects import (OPENING, PAD_LENGTH, compute_figures, data_relative, interleave, object_files,
                                    prepare, summary)
from frida_bt.backends.sim.scenes import load_spec
from frida_bt.testing.shapes import l_bracket_obj

pytestmark = pytest.mark.sim

CRATE = "".join(f"v {x} {y} {z}\n" for x in (0, 0.1) for y in (0, 0.1) for z in (0, 0.1)) + (
    "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n")
"""A 10 cm cube: 100 mm across its faces, 90 mm across the cap the pads' 45 mm reach over an edge: wider than
the opening however it is turned."""


@pytest.fixture
def files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv(meshes.CACHE_ENV, str(tmp_path / "cache"))
    d = tmp_path / "objects"
    d.mkdir()
    (d / "bracket.obj").write_text(l_bracket_obj())
    (d / "crate.obj").write_text(CRATE)
    (d / "sheet.obj").write_text("v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nf 1 2 3\n")
    return d


def test_each_file_gets_a_scene_and_the_unusable_and_ungraspable_are_named(files: Path, tmp_path: Path) -> None:
    found = object_files(str(files / "*.obj"))
    assert [f.name for f in found] == ["bracket.obj", "crate.obj", "sheet.obj"]
    scenes, widths, unusable = prepare(found, load_spec("empty"), tmp_path)
    assert sorted(scenes) == ["obj_bracket", "obj_crate"]
    assert list(unusable) == ["obj_sheet"] and "zero volume" in unusable["obj_sheet"]
    assert widths["obj_bracket"] < OPENING
    assert widths["obj_crate"] == pytest.approx(0.09, abs=0.001) and widths["obj_crate"] > OPENING
    spec = load_spec(scenes["obj_bracket"])
    assert spec["objects"][0]["label"] == spec["target"] == "obj_bracket"


def test_a_file_in_pybullets_data_is_named_by_the_prefix_not_by_this_machines_path() -> None:
    first = object_files("pybullet_data:random_urdfs/00[0-2]/*.urdf")[0]
    message = f"{first}: no such mesh"
    assert data_relative(message) == "pybullet_data:random_urdfs/000/000.urdf: no such mesh"


def test_the_grip_width_is_that_of_the_narrowest_part_the_pads_can_close_on() -> None:
    cube = np.array([(x, y, z) for x in (0, 0.1) for y in (0, 0.1) for z in (0, 0.1)])
    # over an edge, the pads' 45 mm reach spans a right triangle's hypotenuse: 2 x 45 mm
    assert meshes.grip_width(cube, PAD_LENGTH) == pytest.approx(0.090, abs=0.0005)
    turns = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    cone = np.vstack([np.c_[0.06 * np.cos(turns), 0.06 * np.sin(turns), np.zeros(64)], [(0.0, 0.0, 0.1)]])
    # 100 mm across however it is turned, yet held by its tip: 45 mm down a 60/100 slope, 54 mm across at
    # most (a slanted cut is narrower still)
    assert meshes.min_width(cone) == pytest.approx(0.1, abs=0.001)
    assert 0.045 < meshes.grip_width(cone, PAD_LENGTH) <= 0.054 + 1e-3
    sphere = np.vstack([meshes._sphere_directions(400) * 0.05])
    # a ball 100 mm across: its 45 mm cap is 2 sqrt(45 x 55) = 99.5 mm wide, in every direction
    assert meshes.grip_width(sphere, PAD_LENGTH) == pytest.approx(0.0995, abs=0.002)


def test_summary_counts_successes_clean_picks_and_failures() -> None:
    def one(status: str, code: str | None, clean: bool = True) -> dict[str, object]:
        return {"seed": 0, "status": status, "code": code, "oracle": {"clean": clean}}

    out = summary([one("SUCCESS", None), one("SUCCESS", None, clean=False), one("FAILURE", "NO_GRASP"),
                   {"seed": 3, "status": "LAYOUT_FAILED", "code": None}])
    assert (out["scenes"], out["successes"], out["clean_rate"], out["layout_failed"]) == (3, 2, 0.5, 1)
    assert out["failures"] == {"NO_GRASP": 1} and out["wilson_low"] < 0.667 < out["wilson_high"]


def test_the_compute_ratio_compares_medians_of_the_object_set_and_the_built_in_reference() -> None:
    def one(ms: float, ok: bool = True) -> dict[str, object]:
        return {"status": "SUCCESS" if ok else "FAILURE", "compute_ms": ms}

    out = compute_figures([one(100.0), one(300.0), one(900.0, ok=False)], [one(100.0), one(200.0, ok=False)])
    assert (out["compute_p50_ms"], out["reference_compute_p50_ms"], out["compute_ratio"]) == (300.0, 150.0, 2.0)
    assert (out["compute_success_p50_ms"], out["reference_compute_success_p50_ms"]) == (200.0, 100.0)
    assert out["compute_success_ratio"] == 2.0
    assert compute_figures([one(100.0)], [])["compute_ratio"] is None  # no reference: no ratio, never a guess


def test_the_reference_runs_take_turns_with_the_object_runs() -> None:
    # 3 reference runs among 10: one after each third of the objects, none bunched at the end
    assert interleave(list("abcdefghij"), [1, 2, 3]) == [*"abcd", 1, *"efg", 2, *"hij", 3]
    assert interleave(list("ab"), [1, 2, 3, 4, 5]) == ["a", 1, 2, "b", 3, 4, 5]
    assert interleave([], [1, 2]) == [1, 2] and interleave(list("abc"), []) == list("abc")


@pytest.mark.slow
def test_the_bench_reports_per_object_pooled_and_apart(files: Path, tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    (files / "sheet.obj").unlink()
    runs = tmp_path / "runs.jsonl"
    assert bench_main(["trees/pick.yaml", "--objects", str(files / "*.obj"), "--scenes-per-object", "1",
                       "--reference", "can", "--reference-scenes", "1",
                       "--seed", "0", "--backend", "sim", "--runs-out", str(runs), "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert data["bench"] == "objects" and data["files"] == 2
    assert sorted(data["per_object"]) == ["obj_bracket", "obj_crate"]
    assert data["per_object"]["obj_bracket"]["graspable"] and not data["per_object"]["obj_crate"]["graspable"]
    assert data["ungraspable"]["objects"] == ["obj_crate"] and data["ungraspable"]["scenes"] == 1
    assert data["pooled"]["scenes"] == 1  # the bracket alone: the crate is counted apart
    assert data["pooled"]["successes"] == data["per_object"]["obj_bracket"]["successes"]
    lines = [json.loads(line) for line in runs.read_text().splitlines()]
    assert [(r["object"], r["seed"]) for r in lines] == [("obj_bracket", 0), ("obj_crate", 0), ("can", 0)]
    # the built-in can ran beside them, in the same bench: the ratio of the bracket's compute to the can's
    assert data["reference"]["objects"] == ["can"] and data["reference"]["scenes"] == 1
    ms = {r["object"]: r["compute_ms"] for r in lines}
    assert data["compute_ratio"] == pytest.approx(ms["obj_bracket"] / ms["can"], abs=0.002)


def test_distractors_are_drawn_from_the_seed_among_the_built_in_set(tmp_path: Path) -> None:
    from frida_bt.backends.sim.scenes import generate
    from frida_bt.bench._runner import scene_file, scene_for_workers
    from frida_bt.bench.objects import DISTRACTOR_KINDS, distractor_count, distractor_scene

    assert (distractor_count("4"), distractor_count("3-6")) == ((4, 4), (3, 6))
    scene = distractor_scene(None, (3, 6), "can", tmp_path)
    counts = set()
    for seed in range(12):
        layout = generate(scene, seed)
        assert layout.target == "can" and [p.spec.kind for p in layout.objects][0] == "can"
        kinds = [p.spec.kind for p in layout.objects[1:]]
        assert set(kinds) <= set(DISTRACTOR_KINDS) - {"can"}  # never a second can to mistake for the target
        counts.add(len(kinds))
        assert generate(scene, seed) == layout  # the same seed, the same layout
        spec = scene_for_workers(scene)
        assert generate(spec, seed) == layout  # and from the spec a Ray worker gets
        with scene_file(spec) as path:  # and from the file a run is given
            assert generate(path, seed) == layout
    assert counts <= {3, 4, 5, 6} and len(counts) > 1


def test_an_object_file_gets_distractors_too(files: Path, tmp_path: Path) -> None:
    from frida_bt.backends.sim.scenes import generate

    scenes, _, _ = prepare(object_files(str(files / "bracket.obj")), load_spec("empty"), tmp_path, (3, 3))
    layout = generate(scenes["obj_bracket"], 0)
    assert [p.name for p in layout.objects][0] == "obj_bracket" and len(layout.objects) == 4


@pytest.mark.parametrize(("flags", "says"), [
    (["--distractors", "6-3"], "argument --distractors: '6-3': a count N or a range LO-HI"),
    (["object=cutlery", "--distractors", "3"], "--distractors: object=cutlery is not a built-in object"),
    (["object=bottle", "--backend", "fake", "--distractors", "3"], "--distractors lays objects out in a sim scene"),
])
def test_a_bad_distractors_flag_is_refused(flags: list[str], says: str, capsys: pytest.CaptureFixture[str]) -> None:
    from frida_bt.cli import main

    assert main(["bench", "trees/pick.yaml", *flags, "--scenes", "1"]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err


def test_a_run_given_a_scene_spec_lays_it_out_and_judges_its_object(tmp_path: Path) -> None:
    # What a Ray worker (and every bench worker) is given for a scene file: its checked spec.
    from frida_bt.bench._runner import scene_for_workers
    from frida_bt.bench.objects import distractor_scene
    from frida_bt.bench.tree import one_run

    spec = scene_for_workers(distractor_scene(None, (3, 3), "bottle", tmp_path))
    pick = str(Path(__file__).resolve().parents[2] / "trees" / "pick.yaml")
    run = one_run(pick, {"object": "bottle"}, "sim", 0, None, 0.3, spec)
    assert (run["status"], run["code"], run["oracle"]["target"]) == ("FAILURE", "TIMEOUT", "bottle")
