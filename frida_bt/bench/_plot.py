"""``frida-bt bench ... --plot OUT.png``: a bench's JSON line drawn, where looking beats reading.

Task benches (a tree, ``pool``, a tree with ``--objects``) draw success: by seed (each
scene's outcome, and the success rate so far with its Wilson 95% interval, which ends
at the line's ``success_rate`` and ``wilson_low``/``wilson_high``), or by object / by
part (each one's rate with its interval, the pooled rate behind them).  Component
benches with a ``latency`` key (plan, tick, embed, ros2) draw each series' histogram
on a log time axis.

:func:`plot_data` turns a JSON line into exactly what is drawn (tests compare it with
the line); :func:`draw` draws it with matplotlib, imported only here, and only when
a plot is asked for.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

from frida_bt.bench.tree import wilson
from frida_bt.errors import UsageError

PLOTTABLE = ("tree", "pool", "plan", "tick", "embed", "ros2")
"""Benches whose JSON line has something to draw: success by seed/object, or a ``latency`` key."""
FORMATS = (".png", ".svg")
SIZE_IN = (9.0, 4.5)
DPI = 110


def check_plot(path: str | None, bench: str) -> None:
    """Fail before the run if ``--plot PATH`` cannot be honoured (exit 2 with a hint)."""
    if path is None:
        return
    from frida_bt.cli_checks import check_output

    check_output(path, "--plot")
    if Path(path).suffix.lower() not in FORMATS:
        raise UsageError(f"--plot {path}: unknown image format '{Path(path).suffix}'; hint: end the name in "
                         + " or ".join(FORMATS))
    if bench not in PLOTTABLE:
        raise UsageError(f"--plot: bench '{bench}' has no success rate or latency to draw; hint: --plot works "
                         f"with a tree and with {', '.join(b for b in PLOTTABLE if b != 'tree')}")
    if importlib.util.find_spec("matplotlib") is None:
        raise UsageError("--plot needs matplotlib; hint: pip install 'frida-bt[plot]'")


def plot_data(line: dict[str, Any]) -> dict[str, Any]:
    """Return what ``draw`` draws for a bench's JSON line: ``kind`` "seeds", "groups" or "latency"."""
    bench = line.get("bench")
    if bench == "objects":
        return _groups(line, "object", {k: v for k, v in line["per_object"].items()}, line["pooled"])
    if bench == "pool":
        parts = {_part_label(p): {"successes": p["successes"], "scenes": p["scenes"]} for p in line["by_part"]}
        trees = sorted({str(p.get("tree")) for p in line["by_part"]})
        return {**_groups(line, "part", parts, line), "title": f"bench pool of {', '.join(trees)}: {len(parts)} parts"}
    if bench == "tree":
        return _seeds(line)
    if "latency" in line:
        return {"kind": "latency", "title": _title(line), "series": [
            {"name": name, **h} for name, h in line["latency"].items()]}
    raise UsageError(f"--plot: a '{bench}' bench line has no success rate or latency to draw")


def _title(line: dict[str, Any]) -> str:
    words = [f"bench {line.get('tree') or line.get('bench')}"]
    words += [f"{k}={v}" for k, v in (line.get("params") or {}).items()]
    words += [f"scene {Path(line['scene']).stem}"] if line.get("scene") else []
    return " ".join(words)


def _part_label(part: dict[str, Any]) -> str:
    params = part.get("params") or {}
    return str(params.get("object") or Path(str(part.get("scene") or part.get("tree"))).stem)


def _seeds(line: dict[str, Any]) -> dict[str, Any]:
    """Each seed's outcome (1, 0, or None: not laid out) and the running rate with its Wilson interval."""
    skipped, failed = set(line.get("layout_failed_seeds", [])), set(line.get("failed_seeds", []))
    seeds = list(range(line["seed"], line["seed"] + line["scenes"] + len(skipped)))
    outcomes = [None if s in skipped else int(s not in failed) for s in seeds]
    rate, low, high = [], [], []
    ok = n = 0
    for outcome in outcomes:
        if outcome is not None:
            ok, n = ok + outcome, n + 1
        lo, hi = wilson(ok, n)
        rate.append(round(ok / n, 4) if n else None)
        low.append(round(lo, 4))
        high.append(round(hi, 4))
    return {"kind": "seeds", "title": _title(line), "seeds": seeds, "outcomes": outcomes,
            "rate": rate, "low": low, "high": high}


def _groups(line: dict[str, Any], label: str, groups: dict[str, dict[str, Any]],
            pooled: dict[str, Any]) -> dict[str, Any]:
    names = list(groups)
    successes = [groups[k]["successes"] for k in names]
    scenes = [groups[k]["scenes"] for k in names]
    bounds = [wilson(s, n) for s, n in zip(successes, scenes)]
    return {"kind": "groups", "title": _title(line), "label": label, "names": names,
            "successes": successes, "scenes": scenes,
            "rate": [round(s / n, 4) if n else None for s, n in zip(successes, scenes)],
            "low": [round(lo, 4) for lo, _ in bounds], "high": [round(hi, 4) for _, hi in bounds],
            "pooled": {k: pooled[k] for k in ("scenes", "successes", "success_rate", "wilson_low", "wilson_high")}}


def draw(data: dict[str, Any], path: str | Path) -> None:
    """Draw ``plot_data``'s output to ``path`` (.png or .svg)."""
    import matplotlib

    matplotlib.use("Agg")  # no display: the file is the output
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=SIZE_IN, dpi=DPI)
    {"seeds": _draw_seeds, "groups": _draw_groups, "latency": _draw_latency}[data["kind"]](ax, data)
    ax.set_title(data["title"], fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _draw_seeds(ax: Any, data: dict[str, Any]) -> None:
    seeds, outcomes = data["seeds"], data["outcomes"]
    ax.fill_between(seeds, data["low"], data["high"], color="tab:blue", alpha=0.2, step="post",
                    label="Wilson 95% interval")
    ax.step(seeds, [r if r is not None else float("nan") for r in data["rate"]], where="post", color="tab:blue",
            label=f"success rate so far: {data['rate'][-1]:.3f} [{data['low'][-1]:.3f}, {data['high'][-1]:.3f}]")
    # Each seed's outcome as a mark above (success) or below (failure) the rate's range.
    for value, y, colour, marker, name in ((1, 1.04, "tab:green", "o", "success"), (0, -0.04, "tab:red", "x", "failure"),
                                           (None, 0.5, "grey", "s", "not laid out")):
        xs = [s for s, o in zip(seeds, outcomes) if o == value]
        if xs:
            ax.scatter(xs, [y] * len(xs), color=colour, marker=marker, s=14, label=f"{name} ({len(xs)})",
                       clip_on=False)
    ax.set_xlabel("seed")
    ax.set_ylabel("success")
    ax.set_ylim(-0.08, 1.08)
    ax.legend(fontsize=8, loc="lower left")


def _draw_groups(ax: Any, data: dict[str, Any]) -> None:
    x = list(range(len(data["names"])))
    pooled = data["pooled"]
    ax.axhspan(pooled["wilson_low"], pooled["wilson_high"], color="tab:blue", alpha=0.15)
    ax.axhline(pooled["success_rate"], color="tab:blue", linewidth=1,
               label=f"pooled {pooled['successes']}/{pooled['scenes']} = {pooled['success_rate']:.3f} "
                     f"[{pooled['wilson_low']:.3f}, {pooled['wilson_high']:.3f}]")
    rate = [r if r is not None else float("nan") for r in data["rate"]]
    below = [max(0.0, r - lo) for r, lo in zip(rate, data["low"])]
    above = [max(0.0, hi - r) for r, hi in zip(rate, data["high"])]
    ax.errorbar(x, rate, yerr=[below, above], fmt="o", color="black", capsize=3, markersize=4,
                label=f"per {data['label']}, Wilson 95%")
    ax.set_xticks(x, [f"{n}\n{s}/{c}" for n, s, c in zip(data["names"], data["successes"], data["scenes"])],
                  fontsize=7, rotation=90 if len(x) > 8 else 0)
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.05)
    ax.legend(fontsize=8, loc="lower left")


def _draw_latency(ax: Any, data: dict[str, Any]) -> None:
    units = {s["unit"] for s in data["series"]}
    for s in data["series"]:
        if s["counts"]:
            ax.stairs(s["counts"], s["edges"], label=f"{s['name']} (n={s['n']})", linewidth=1.5)
    ax.set_xscale("log")
    ax.set_xlabel("/".join(sorted(units)) + " (log scale)")
    ax.set_ylabel("count")
    ax.legend(fontsize=8)


def write_plot(line: dict[str, Any], path: str | Path) -> None:
    """Draw a bench's JSON line to ``path``."""
    draw(plot_data(line), path)
