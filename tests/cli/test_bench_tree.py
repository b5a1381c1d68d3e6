"""bench TREE: the re-perceive branch and attempt counts on the fakes; scenes that cannot be laid out."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from frida_bt.bench.tree import LAYOUT_FAILED, layout_problem, aggregate
from frida_bt.cli import main

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
RE_PERCEIVE = "pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/re_perceive"
CROWD = ("name: crowd\narea: {x: 0.0, y: -0.45}\nobjects:\n  - {kind: bottle}\n"
         "distractors: {count: [0, 1], kinds: [plate]}\n")
"""A plate distractor has no room beside the bottle: seed 1 draws none and lays out, seeds 0, 2-5 draw one."""


def _bench(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    assert main(["bench", *args, "--json", "-"]) == 0
    return json.loads(capsys.readouterr().out)


def test_bench_counts_the_second_look_and_every_attempt(capsys: pytest.CaptureFixture[str]) -> None:
    # the first look's 5 frontal + 5 top candidates close on nothing, the second look's first one holds
    data = _bench(capsys, str(PICK), "object=bottle", "--scenes", "2", "--backend", "fake",
                  "--inject", "close=slip*10,ok")
    assert (data["successes"], data["branches"][RE_PERCEIVE]) == (2, 2)
    assert data["attempts_mean"] == 11.0
    assert data["compute_per_attempt_p50_ms"] <= data["compute_p50_ms"]


def test_a_detection_failure_is_not_counted_as_a_second_look(capsys: pytest.CaptureFixture[str]) -> None:
    data = _bench(capsys, str(PICK), "object=bottle", "--scenes", "2", "--backend", "fake", "--inject", "detect=miss")
    assert data["failures"] == {"OBJECT_NOT_FOUND": 2}
    assert RE_PERCEIVE not in data["branches"] and "attempts_mean" not in data


def test_the_plan_behind_a_declined_choice_is_not_a_fallback(capsys: pytest.CaptureFixture[str]) -> None:
    configs = "pick/pick_or_recover/cutlery_or_gpd/gpd_pick/looks/first_look/undisturbed/grasp_configs"
    # frontal first: frontal is the plan; its misses send two runs to top.  grasp_config's
    # is_tall (behind the declined not_frontal) and the return (behind a declined stay_lifted)
    # are plans too, not fallbacks.
    data = _bench(capsys, str(PICK), "object=bottle", "--scenes", "2", "--backend", "fake",
                  "--inject", "close=miss*5,ok")
    assert data["branches"][f"{configs}/frontal_first/top_grasps"] == 2
    assert not [b for b in data["branches"] if b.endswith(("/frontal_grasps", "/is_tall", "stay_or_return/return"))]
    # top first: top is the plan, frontal (or low, for a low object) the fallback
    data = _bench(capsys, str(PICK), "object=bottle", "first_config=top", "--scenes", "2", "--backend", "fake",
                  "--inject", "close=miss*5,ok")
    assert f"{configs}/top_first/top_grasps_first" not in data["branches"]
    assert data["branches"][f"{configs}/top_first/after_top"] == 2
    assert f"{configs}/top_first/after_top/frontal_grasps_after" not in data["branches"]


def test_runs_out_names_each_run_and_where_it_failed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    runs = tmp_path / "runs.jsonl"
    _bench(capsys, str(PICK), "object=bottle", "--scenes", "2", "--seed", "7", "--backend", "fake",
           "--inject", "detect=miss", "--runs-out", str(runs))
    lines = [json.loads(line) for line in runs.read_text().splitlines()]
    assert [(r["seed"], r["status"], r["code"]) for r in lines] == [(7, "FAILURE", "OBJECT_NOT_FOUND"),
                                                                    (8, "FAILURE", "OBJECT_NOT_FOUND")]
    assert lines[0]["failure"]["node"].endswith("first_look/find_object/detect_and_cluster/detect")
    assert "phases" not in lines[0]


def test_a_scene_that_cannot_be_laid_out_is_skipped_and_named(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    scene = tmp_path / "crowd.yaml"
    scene.write_text(CROWD)
    assert layout_problem("sim", str(scene), 1) is None
    assert "could not place 'plate'" in layout_problem("sim", str(scene), 0)
    assert layout_problem("fake", str(scene), 0) is None
    # seeds 2 and 3 cannot be laid out: no physics starts, the bench still writes its line
    data = _bench(capsys, str(PICK), "object=bottle", "--scene", str(scene), "--scenes", "2", "--seed", "2",
                  "--backend", "sim")
    assert (data["scenes"], data["layout_failed"], data["layout_failed_seeds"]) == (0, 2, [2, 3])


def test_skipped_scenes_stay_out_of_the_success_rate() -> None:
    ran = {"status": "SUCCESS", "code": None, "phases": {"world.step": 5.0, "detect": 2.0}, "sim_s": 10.0,
           "wall_s": 1.0, "oracle": None, "branches": [], "attempts": 2, "compute_ms": 2.0}
    runs = [{**ran, "seed": 1}, {"seed": 0, "status": LAYOUT_FAILED, "code": None, "layout_error": "no room"}]
    out = aggregate(runs, 1.0)
    assert (out["scenes"], out["successes"], out["success_rate"], out["failed_seeds"]) == (1, 1, 1.0, [])
    assert (out["layout_failed"], out["layout_failed_seeds"]) == (1, [0])
    assert (out["compute_p50_ms"], out["compute_per_attempt_p50_ms"], out["sim_per_wall"]) == (2.0, 1.0, 10.0)


def test_the_clean_rate_is_over_the_successful_runs() -> None:
    def one(seed: int, status: str, clean: bool) -> dict[str, object]:
        return {"seed": seed, "status": status, "code": None if status == "SUCCESS" else "X", "phases": {},
                "sim_s": 1.0, "wall_s": 1.0, "oracle": {"clean": clean}, "branches": []}

    out = aggregate([one(0, "SUCCESS", True), one(1, "SUCCESS", False), one(2, "FAILURE", True),
                     one(3, "SUCCESS", True)], 1.0)
    assert (out["success_rate"], out["clean_rate"]) == (0.75, 0.6667)


def test_pool_sums_the_parts_and_keeps_each_parts_seeds(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    def line(obj: str, ok: int, held: float, failed: list[int]) -> str:
        return json.dumps({"bench": "tree", "tree": "trees/pick.yaml", "params": {"object": obj}, "scene": obj,
                           "seed": 2000, "scenes": 50, "successes": ok, "failures": {"CANDIDATES_EXHAUSTED": 50 - ok},
                           "failed_seeds": failed, "layout_failed": 0, "layout_failed_seeds": [], "sim_s": 100.0,
                           "sim_per_wall": 10.0 if obj == "can" else 5.0, "compute_p50_ms": 500.0,
                           "oracle": {"held": held}})
    (tmp_path / "a.jsonl").write_text(line("can", 49, 0.96, [2007]) + "\n" + line("mug", 45, 0.9, [2001]) + "\n")
    data = _bench(capsys, "pool", str(tmp_path / "a.jsonl"))
    assert (data["parts"], data["scenes"], data["successes"], data["success_rate"]) == (2, 100, 94, 0.94)
    assert data["failures"] == {"CANDIDATES_EXHAUSTED": 6} and data["held"] == 0.93
    assert (data["wilson_low"], data["wilson_high"]) == (0.8752, 0.9722)
    assert data["sim_per_wall"] == round(200 / 30, 3)  # 10 wall s for the can, 20 for the mug
    assert [p["failed_seeds"] for p in data["by_part"]] == [[2007], [2001]]


def test_a_bench_for_an_object_no_scene_object_is_refused_at_once(capsys: pytest.CaptureFixture[str]) -> None:
    from frida_bt.bench.tree import missing_object_problem
    from frida_bt.cli import main

    assert missing_object_problem("sim", None, {"object": "bottle"}) is None
    assert missing_object_problem("sim", "cutlery", {"object": "cutlery"}) is None  # any fork, knife or spoon
    assert missing_object_problem("fake", None, {"object": "fork"}) is None  # the fakes' scene is scripted
    kitchen = str(Path(__file__).resolve().parents[2] / "examples/my_robot/scenes/kitchen.yaml")
    assert missing_object_problem("sim", kitchen, {"object": "cup"}) is None
    pick = str(Path(__file__).resolve().parents[2] / "trees/pick.yaml")
    assert main(["bench", pick, "object=fork", "--backend", "sim", "--scenes", "20"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: no object of scene 'default' is a fork") and "scenes with one: cutlery" in err
