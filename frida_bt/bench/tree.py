"""A tree over N seeded scenes: success rate with its Wilson interval, failures, branches, phases.

``frida-bt bench trees/pick.yaml object=bottle --scenes 50 --seed 0 --workers 2 --json -``
runs the tree once per scene, scene i with seed S + i, in W worker
processes, and writes one JSON line.  ``branches`` counts, per recovery node,
in how many runs it was used: a fallback (selector) child that ran after an
earlier child had run (a sequence opening with a branch choice that declined
did not run, in either place), or a retry/try_each whose child failed and ran
again.
Phases are per-run wall ms per top-level phase (see :mod:`frida_bt.runtime`),
summarised as p50 and p95 across runs; ``compute_p50_ms`` is the per-run wall
time outside physics (perception, grasps, planning, ticking), for the whole
run with every retry; ``attempts_mean`` counts grasp attempts per run (runs of
a ``pre_grasp`` node) and ``compute_per_attempt_p50_ms`` is the median of a
run's compute divided by its attempts; ``sim_per_wall`` is the sim seconds per
wall second of the runs.  ``--scene``
picks the sim scene that every run lays out with its own seed; a seed for
which the scene cannot be laid out is not run: it is counted in
``layout_failed`` and named in ``layout_failed_seeds``, outside ``scenes`` and
the success rate, instead of stopping the bench.  ``--runs-out PATH`` also
writes each run as a JSON line (seed, status, failure with its node and
message, oracle, branches, attempts): the causes behind the aggregate.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

from frida_bt.errors import UsageError

from ._runner import check_address, portable, run_jobs, scene_file, scene_for_workers

WILSON_Z = 1.959963984540054
"""Two-sided 95% normal quantile."""
LAYOUT_FAILED = "LAYOUT_FAILED"
"""The status of a bench run whose scene could not be laid out for its seed (not run, not counted)."""
ATTEMPT_NODE = "pre_grasp"
"""The first move of every grasp attempt (grasp_attempt.yaml, flat_attempt.yaml): its runs count attempts."""
PHYSICS_PHASE = "world.step"
"""The phase that is physics (motion execution); every other phase is compute: perception,
grasps, planning and the tree itself."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``frida-bt bench TREE``."""
    parser.add_argument("params", nargs="*", help="tree params k=v")
    parser.add_argument("-I", "--include-dir", dest="include_dirs", action="append", default=[], metavar="DIR",
                        help="also search DIR for included trees (repeatable)")
    parser.add_argument("--scenes", type=int, default=20, help="number of seeded scenes (runs)")
    parser.add_argument("--seed", type=int, default=0, help="scene i uses seed SEED + i")
    parser.add_argument("--workers", type=int, default=1, help="worker processes")
    parser.add_argument("--backend", default=None,
                        help="sim | fake | ros2 (a served sim in a child process, reset to each seed; default: sim)")
    parser.add_argument("--inject", default=None, help="fake backend failure script, for every run")
    parser.add_argument("--max-sim-time", type=float, default=600.0, help="per-run limit, sim seconds")
    parser.add_argument("--scene", default=None, help="sim scene name or YAML file; each run lays it out with its seed")
    parser.add_argument("--runs-out", default=None, metavar="PATH",
                        help="also write one JSON line per run (seed, status, failure, oracle, branches) to PATH")
    from ._runner import add_arguments as ray_arguments
    from .objects import add_arguments as object_set_arguments

    ray_arguments(parser)
    object_set_arguments(parser)


def wilson(successes: int, n: int, z: float = WILSON_Z) -> tuple[float, float]:
    """Return the Wilson score interval of a success rate (95% by default)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def _history(records: list[dict[str, Any]]) -> dict[str, list[str]]:
    """Return, per node path, the statuses a run's trace recorded for it in order."""
    history: dict[str, list[str]] = {}
    for rec in (r for r in records if r.get("kind") == "tick"):
        for path, status in rec.get("status", {}).items():
            history.setdefault(path, []).append(status)
    return history


def branches_used(root: Any, history: dict[str, list[str]]) -> list[str]:
    """Return the recovery nodes a run used, from its trace's status history (``_history``) and the live tree.

    A selector child that is, or opens with, a branch choice (``failure_is``, ``is_true``...)
    that never held was only asked, not used: it is not counted, and the first child after it
    that ran is the plan, not a fallback (pick's return to nav_pose behind a declined
    stay_lifted, grasp_config's is_tall behind a declined not_frontal).
    """
    import py_trees

    from frida_bt.trace import node_paths, preorder

    paths = node_paths(root)
    used = []
    for node in preorder(root):
        path = paths[id(node)]
        if isinstance(node, py_trees.composites.Selector):
            tried = [paths[id(c)] for c in node.children if paths[id(c)] in history
                     and not _declined(c, paths, history)]
            used += tried[1:]  # the first child that did not decline is the plan, the rest fallbacks
        elif _is_retry(node) and node.children:
            child = history.get(paths[id(node.children[0])], [])
            if "FAILURE" in child[:-1]:  # failed, then ran again
                used.append(path)
    return sorted(used)


def _declined(node: Any, paths: dict[int, str], history: dict[str, list[str]]) -> bool:
    """True for a branch choice that never succeeded, or a sequence that opens with one."""
    import py_trees

    from frida_bt.behaviours.conditions import Choice

    if isinstance(node, py_trees.composites.Sequence) and node.children:
        node = node.children[0]
    return isinstance(node, Choice) and "SUCCESS" not in history.get(paths[id(node)], [])


def attempts_made(history: dict[str, list[str]]) -> int:
    """Return how many grasp attempts a run made: completed runs of nodes named ``ATTEMPT_NODE``.

    The trace records every completion of a ticked node, so a failed pre-grasp counts too.
    """
    return sum(s in ("SUCCESS", "FAILURE") for path, statuses in history.items()
               if path.rsplit("/", 1)[-1] == ATTEMPT_NODE for s in statuses)


def _is_retry(node: Any) -> bool:
    name = type(node).__name__.lower()
    return "retry" in name or "tryeach" in name or "try_each" in name


def one_run(tree: str, params: dict[str, Any], backend: str, seed: int, inject: str | None,
            max_sim_time: float, scene: str | dict[str, Any] | None = None,
            search_path: tuple[str, ...] = ()) -> dict[str, Any]:
    """Run the tree once (in a worker) and return what the aggregate needs (``scene``: a name, file or spec)."""
    from frida_bt.runtime import load_tree, run
    from frida_bt.trace import Trace

    problem = layout_problem(backend, scene, seed)
    if problem is not None:
        return {"seed": seed, "status": LAYOUT_FAILED, "code": None, "layout_error": problem}

    root = load_tree(tree, search_path=search_path, **params)
    trace = Trace(timings=False)
    with scene_file(scene) as path:
        result = run(root, backends=backend, seed=seed, inject=inject, max_sim_time=max_sim_time, trace=trace,
                     scene=path)
    trace.close()
    return run_summary(seed, result, root, trace.records, result.oracle)


def run_summary(seed: int, result: Any, root: Any, records: list[dict[str, Any]],
                oracle: dict[str, Any] | None) -> dict[str, Any]:
    """Return what the aggregate needs of one finished run (its trace's records, the oracle that judged it)."""
    history = _history(records)
    return {"seed": seed, "status": result.status, "code": result.failure.code if result.failure else None,
            "failure": result.failure.as_dict() if result.failure else None,
            "phases": result.phases, "sim_s": result.sim_time_s, "wall_s": result.wall_time_s,
            "oracle": oracle, "branches": branches_used(root, history),
            "attempts": attempts_made(history),
            "compute_ms": sum(ms for name, ms in result.phases.items() if name != PHYSICS_PHASE)}


def scene_labels(scene: str | None) -> set[str]:
    """Return the detection labels a sim scene can hold: its objects' and its distractors' kinds."""
    from frida_bt.backends.sim.objects import LIBRARY
    from frida_bt.backends.sim.scenes import load_spec

    spec = load_spec(scene or "default")
    kinds = [o.get("kind") for o in spec.get("objects") or [] if isinstance(o, dict)]
    kinds += list((spec.get("distractors") or {}).get("kinds") or [])
    return {LIBRARY[k].label for k in kinds if k in LIBRARY}


def missing_object_problem(backend: str, scene: str | None, params: dict[str, Any]) -> str | None:
    """Return why no run could find the tree's ``object`` in the scene (and which scenes have one), or None.

    Every seed lays out the same kinds, so a bench for an object the scene never holds would run
    N times to N OBJECT_NOT_FOUND; it is refused at once instead.
    """
    from frida_bt.constants import CUTLERY_NAMES

    wanted = params.get("object")
    if backend != "sim" or not isinstance(wanted, str) or not wanted:
        return None
    from frida_bt.backends.sim.scenes import scene_names

    def holds(labels: set[str]) -> bool:
        return wanted in labels or (wanted == "cutlery" and bool(labels & set(CUTLERY_NAMES)))

    if holds(scene_labels(scene)):
        return None
    having = [name for name in scene_names() if holds(scene_labels(name))]
    return (f"no object of scene '{scene or 'default'}' is a {wanted}, so every run would fail OBJECT_NOT_FOUND; "
            + (f"scenes with one: {', '.join(having)} (--scene NAME)" if having
               else "no packaged scene has one: give --scene FILE with it"))


def layout_problem(backend: str, scene: str | dict[str, Any] | None, seed: int) -> str | None:
    """Return why the sim cannot lay out ``scene`` for ``seed``, or None (also off the sim).

    The layout is pure numpy and takes milliseconds, so checking it first keeps a
    physics client from being started for a world that cannot be built.
    """
    if backend != "sim":
        return None
    from frida_bt.backends.sim.scenes import LayoutError, generate

    try:
        generate(scene or "default", seed)
    except LayoutError as e:
        return str(e)
    return None


def _pct(values: list[float], q: int) -> float:
    if len(values) == 1:
        return values[0]
    return statistics.quantiles(values, n=100, method="inclusive")[q - 1]


def aggregate(runs: list[dict[str, Any]], wall_s: float) -> dict[str, Any]:
    """Fold per-run summaries into the bench's JSON fields (scenes that could not be laid out apart)."""
    skipped = sorted(r["seed"] for r in runs if r["status"] == LAYOUT_FAILED)
    runs = [r for r in runs if r["status"] != LAYOUT_FAILED]
    n = len(runs)
    ok = sum(r["status"] == "SUCCESS" for r in runs)
    low, high = wilson(ok, n)
    phases: dict[str, list[float]] = {}
    for r in runs:
        for name, ms in r["phases"].items():
            phases.setdefault(name, []).append(ms)
    out: dict[str, Any] = {
        "scenes": n, "successes": ok, "success_rate": round(ok / n, 4) if n else 0.0,
        "wilson_low": round(low, 4), "wilson_high": round(high, 4), **clean_rate(runs),
        "failures": dict(sorted(Counter(r["code"] for r in runs if r["code"]).items())),
        "failed_seeds": sorted(r["seed"] for r in runs if r["status"] != "SUCCESS"),
        "layout_failed": len(skipped), "layout_failed_seeds": skipped,
        "branches": dict(sorted(Counter(b for r in runs for b in r["branches"]).items())),
        "phase_p50_ms": {k: round(_pct(v, 50), 3) for k, v in phases.items()},
        "phase_p95_ms": {k: round(_pct(v, 95), 3) for k, v in phases.items()},
        "wall_s": round(wall_s, 3), "sim_s": round(sum(r["sim_s"] for r in runs), 3),
        "run_wall_p50_s": round(_pct([r["wall_s"] for r in runs], 50), 4) if n else 0.0,
    }
    compute = [r["compute_ms"] for r in runs if "compute_ms" in r]
    if compute:
        run_wall = sum(r["wall_s"] for r in runs)
        out.update(compute_p50_ms=round(_pct(compute, 50), 1), compute_p95_ms=round(_pct(compute, 95), 1),
                   sim_per_wall=round(out["sim_s"] / run_wall, 3) if run_wall else 0.0)
    tried = [r for r in runs if r.get("attempts")]
    if tried:
        # A run's compute spread over its grasp attempts (the first attempt carries the perception).
        per = [r["compute_ms"] / r["attempts"] for r in tried]
        out.update(attempts_mean=round(statistics.fmean(r["attempts"] for r in tried), 3),
                   compute_per_attempt_p50_ms=round(_pct(per, 50), 1))
    oracle = _oracle_aggregate([r["oracle"] for r in runs if r["oracle"]])
    if oracle:
        out["oracle"] = oracle
    return out


def clean_rate(runs: list[dict[str, Any]]) -> dict[str, float]:
    """Return ``clean_rate``: the share of successful runs whose oracle judged the pick clean (the arm
    touched nothing but its target, nothing knocked over); empty when no run reports it."""
    judged = [bool(r["oracle"]["clean"]) for r in runs
              if r["status"] == "SUCCESS" and r.get("oracle") and "clean" in r["oracle"]]
    return {"clean_rate": round(sum(judged) / len(judged), 4)} if judged else {}


def _oracle_aggregate(oracles: list[dict[str, Any]]) -> dict[str, float]:
    """Booleans become rates, numbers means, lists the rate of runs where they are empty
    (``arm_collisions_none``: no arm collision), over the runs that report them."""
    values: dict[str, list[float]] = {}
    for o in oracles:
        for k, v in o.items():
            if isinstance(v, (bool, int, float)):
                values.setdefault(k, []).append(float(v))
            elif isinstance(v, (list, tuple)):
                values.setdefault(f"{k}_none", []).append(float(not v))
    return {k: round(statistics.fmean(v), 4) for k, v in sorted(values.items())}


def write_runs(path: Path, runs: list[dict[str, Any]]) -> None:
    """Write one JSON line per run, in seed order, without its phase timings (the cause of each
    failure, not how long it took, is what a per-run file is read for)."""
    import json

    with path.open("w") as f:
        for r in runs:
            f.write(json.dumps({k: v for k, v in r.items() if k != "phases"}, sort_keys=True) + "\n")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the scenes (with a progress bar on stderr) and return the JSON line."""
    from rich.console import Console

    from frida_bt import trees
    from frida_bt.backends import resolve_backend

    check_address(args.ray)  # before the params: `--ray object=bottle` took one of them
    search_path = tuple(args.include_dirs)
    params = trees.parse_cli_params(trees.load_spec(args.tree, search_path=search_path), args.params)
    backend, note = resolve_backend(args.backend)
    if note:
        Console(stderr=True).print(note, markup=False)
    if args.objects:  # each object is the run's object, in a scene made for it
        from .objects import run_objects

        return run_objects(args, params, backend)
    if args.ray is not None and backend == "ros2":
        raise UsageError("--ray runs the scenes in Ray workers; --backend ros2 serves them from this machine: "
                         "choose one")
    if args.distractors is not None and backend == "fake":
        raise UsageError("--distractors lays objects out in a sim scene; the fakes have none: --backend sim")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="frida_bt_bench_") as tmp:
        scene = args.scene
        if args.distractors is not None:
            from .objects import distractor_scene

            scene = str(distractor_scene(args.scene, args.distractors, params.get("object"), Path(tmp)))
        problem = missing_object_problem(backend, scene, params)
        if problem is not None:
            raise UsageError(problem)
        runs = _run_scenes(args, params, backend, scene, search_path)
    if args.runs_out:
        write_runs(Path(args.runs_out), runs)
    out = {"bench": "tree", "tree": str(args.tree), "params": {k: str(v) for k, v in params.items()},
           "backend": backend, "scene": args.scene, "seed": args.seed, "workers": args.workers}
    if args.ray is not None:
        out["ray"] = args.ray
    if args.distractors is not None:
        out["distractors"] = list(args.distractors)
    out.update(aggregate(runs, time.perf_counter() - t0))
    return out


def _run_scenes(args: argparse.Namespace, params: dict[str, Any], backend: str, scene: str | None,
                search_path: tuple[str, ...]) -> list[dict[str, Any]]:
    """Run the bench's scenes with a progress bar on stderr; return their summaries in seed order."""
    from rich.console import Console
    from rich.progress import Progress

    jobs = [(portable(args.tree), params, backend, args.seed + i, args.inject, args.max_sim_time,
             scene_for_workers(scene), tuple(portable(d) or d for d in search_path)) for i in range(args.scenes)]
    with Progress(console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task(f"{Path(args.tree).name} x{args.scenes}", total=len(jobs))
        if backend == "ros2":
            from frida_bt.bench.ros2 import run_scenes

            runs = run_scenes(str(args.tree), params, [j[3] for j in jobs], scene, args.max_sim_time,
                              lambda: bar.advance(task))
        else:
            runs = run_jobs(one_run, jobs, workers=args.workers, ray=args.ray, advance=lambda: bar.advance(task))
    return sorted(runs, key=lambda r: r["seed"])
