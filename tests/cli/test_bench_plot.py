"""bench ... --plot: the picture's data is the bench's JSON line; a bad path stops before the run."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from frida_bt.bench._latency import histogram
from frida_bt.bench._plot import plot_data
from frida_bt.bench.tree import LAYOUT_FAILED, aggregate
from frida_bt.cli import main

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"


def _png_size(path: Path) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk (the file must be a PNG to have one)."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def _bench(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    assert main(["bench", *args, "--json", "-"]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_tree_bench_plots_each_seed_and_the_rate_so_far(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "pick.png"
    line = _bench(capsys, str(PICK), "object=bottle", "--scenes", "3", "--seed", "5", "--backend", "fake",
                  "--inject", "detect=miss", "--plot", str(out))
    width, height = _png_size(out)
    assert 600 <= width <= 2000 and 300 <= height <= 1200
    data = plot_data(line)
    assert (data["seeds"], data["outcomes"]) == ([5, 6, 7], [0, 0, 0])
    assert (data["rate"][-1], data["low"][-1], data["high"][-1]) == (
        line["success_rate"], line["wilson_low"], line["wilson_high"])


def test_seed_outcomes_and_the_running_interval_come_from_the_line() -> None:
    ran = {"code": None, "phases": {}, "sim_s": 1.0, "wall_s": 1.0, "oracle": None, "branches": []}
    statuses = ["SUCCESS", "FAILURE", LAYOUT_FAILED, "SUCCESS", "SUCCESS"]
    runs = [{**ran, "seed": 100 + i, "status": s, "code": "NO_GRASP" if s == "FAILURE" else None}
            for i, s in enumerate(statuses)]
    line = {"bench": "tree", "tree": "trees/pick.yaml", "params": {}, "scene": None, "seed": 100,
            **aggregate(runs, 1.0)}
    data = plot_data(line)
    assert data["seeds"] == [100, 101, 102, 103, 104]
    assert data["outcomes"] == [1, 0, None, 1, 1]
    assert data["rate"] == [1.0, 0.5, 0.5, 0.6667, 0.75]
    # 3 of 4 laid-out scenes: the Wilson 95% interval of 3/4, to 4 decimals, as the line has it
    assert (data["low"][-1], data["high"][-1]) == (line["wilson_low"], line["wilson_high"]) == (0.3006, 0.9544)


def test_a_pool_plots_each_part_with_its_interval(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    def part(obj: str, ok: int, failed: list[int]) -> str:
        return json.dumps({"bench": "tree", "tree": "trees/pick.yaml", "params": {"object": obj}, "scene": obj,
                           "seed": 0, "scenes": 20, "successes": ok, "failures": {}, "failed_seeds": failed,
                           "layout_failed": 0, "layout_failed_seeds": [], "sim_s": 10.0, "sim_per_wall": 5.0})
    lines = tmp_path / "parts.jsonl"
    lines.write_text(part("can", 20, []) + "\n" + part("mug", 15, [1, 2, 3, 4, 5]) + "\n")
    out = tmp_path / "pool.svg"
    pooled = _bench(capsys, "pool", str(lines), "--plot", str(out))
    assert out.read_text().lstrip().startswith("<?xml") and "<svg" in out.read_text()
    data = plot_data(pooled)
    assert (data["names"], data["successes"], data["scenes"], data["rate"]) == (
        ["can", "mug"], [20, 15], [20, 20], [1.0, 0.75])
    assert (data["low"][1], data["high"][1]) == (0.5313, 0.8881)  # Wilson 95% of 15/20, 4 decimals
    assert data["pooled"]["success_rate"] == pooled["success_rate"] == 0.875


def test_a_component_bench_plots_its_latency_histograms(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "tick.png"
    line = _bench(capsys, "tick", "--blocks", "4", "--ticks", "20", "--plot", str(out))
    assert _png_size(out)[0] >= 600
    series = {s["name"]: s for s in plot_data(line)["series"]}
    assert set(series) == {"frida", "py_trees"}
    for name, median in (("frida", line["frida_us_per_tick"]), ("py_trees", line["py_trees_us_per_tick"])):
        s = series[name]
        assert (s["unit"], s["n"], sum(s["counts"])) == ("us", 4, 4)
        assert s["edges"] == line["latency"][name]["edges"] and s["edges"][0] <= median <= s["edges"][-1]


def test_the_histogram_puts_every_value_in_its_bin() -> None:
    values = [0.9, 1.0, 1.1, 2.5, 40.0, 40.0]
    h = histogram(values)
    assert h["n"] == 6 and sum(h["counts"]) == 6 and len(h["edges"]) == len(h["counts"]) + 1
    for v in values:
        k = next(i for i in range(len(h["counts"])) if h["edges"][i] <= v < h["edges"][i + 1])
        assert h["counts"][k] >= 1
    assert h["counts"][-1] == 2  # both 40s
    assert all(math.isclose(b / a, 10 ** 0.1, rel_tol=1e-3) for a, b in zip(h["edges"], h["edges"][1:]))
    assert histogram([]) == {"unit": "ms", "n": 0, "edges": [], "counts": []}


@pytest.mark.parametrize(("args", "message"), [
    (["tick", "--plot", "{tmp}/missing/tick.png"], "--plot {tmp}/missing/tick.png: directory {tmp}/missing does not exist"),
    (["tick", "--plot", "{tmp}/tick.jpg"], "--plot {tmp}/tick.jpg: unknown image format '.jpg'"),
    (["ik", "--plot", "{tmp}/ik.png"], "--plot: bench 'ik' has no success rate or latency to draw"),
])
def test_a_bad_plot_is_refused_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                              args: list[str], message: str) -> None:
    assert main(["bench", *[a.format(tmp=tmp_path) for a in args], "--json", "-"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # nothing ran: no JSON line
    assert captured.err.startswith("error: " + message.format(tmp=tmp_path))
