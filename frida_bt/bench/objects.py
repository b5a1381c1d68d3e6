"""A tree over a set of object files: each object alone on the table, N seeded scenes each.

``frida-bt bench trees/pick.yaml --objects 'pybullet_data:random_urdfs/00?/*.urdf' --scenes-per-object 5
--seed 0 --workers 2 --json -`` lays each object (a ``.urdf`` or ``.obj`` file; a
``pybullet_data:`` prefix is pybullet's data directory) out alone with
``--scene``'s table and area (default: the empty scene), in scenes with seeds
S .. S+N-1, runs the tree with ``object=<its label>`` in each, and writes one
JSON line: per object the success rate with its Wilson interval, the clean
rate over its successes and its failure taxonomy; the same pooled over the
objects this gripper can hold; and apart, never dropped, the objects of which
no part the pads can close on is narrower than the opening, at any orientation
(``ungraspable``: they run, and count on their own) and the files the scene
checker refuses (``unusable``, with the reason).  In the same bench, the
built-in objects of ``--reference`` (bottle, can, cup, mug) run alone in the
same table and area, ``--reference-scenes`` seeds each: ``compute_ratio`` is
the object set's median compute per pick over theirs (and
``compute_success_ratio`` the same over successful picks).  ``--runs-out
PATH`` writes each run as a JSON line, with its ``object``.
"""

from __future__ import annotations

import argparse
import glob
import os
import statistics
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import yaml

from frida_bt.errors import UsageError

from ._runner import portable, run_jobs, scene_for_workers
from .tree import LAYOUT_FAILED, clean_rate, one_run, wilson, write_runs

DATA_PREFIX = "pybullet_data:"
OPENING = 0.086
"""Metres: the sim gripper's widest pad-to-pad opening (OPENING is 85 mm, measured 84-87 mm).
An object wider than this at every orientation cannot be held between the pads."""
PAD_LENGTH = 0.045
"""Metres: how far the pads reach along the approach (grasping/hand.py): the depth of the part of an
object that lies between them."""
REFERENCE_KINDS = ("bottle", "can", "cup", "mug")
"""The built-in objects run beside the object set in the same bench, for its compute ratio."""


DISTRACTOR_KINDS = ("apple", "juice_box", "sponge", "can", "cup", "mug")
"""The built-in objects ``--distractors`` draws from (all but the run's own kind): small and tall,
round and boxy, graspable ones among them, as in the pick_distractors bench scene."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The object-set flags of ``frida-bt bench TREE`` (beside the tree bench's own)."""
    parser.add_argument("--objects", default=None, metavar="GLOB",
                        help="object files (.urdf, .obj) to bench one at a time; 'pybullet_data:' = pybullet's data")
    parser.add_argument("--scenes-per-object", type=int, default=5, metavar="N", help="seeded scenes per object")
    parser.add_argument("--distractors", type=distractor_count, default=None, metavar="N|LO-HI",
                        help="place the object among N (or LO to HI, drawn from each seed) built-in distractors: "
                             + ", ".join(DISTRACTOR_KINDS) + " (the run's own kind left out)")
    parser.add_argument("--reference", type=reference_kinds, default=REFERENCE_KINDS, metavar="KIND,...",
                        help="built-in objects run in the same bench, for the compute ratio (default "
                             + ",".join(REFERENCE_KINDS) + "; '' for none)")
    parser.add_argument("--reference-scenes", type=int, default=5, metavar="N",
                        help="seeded scenes per reference object (seeds S .. S+N-1)")


def reference_kinds(text: str) -> tuple[str, ...]:
    """Parse ``--reference``: built-in object kinds, comma separated (empty: none)."""
    from frida_bt.backends.sim.objects import LIBRARY

    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    unknown = [k for k in kinds if k not in LIBRARY]
    if unknown:
        raise argparse.ArgumentTypeError(f"'{','.join(unknown)}': not a built-in object; known: {', '.join(LIBRARY)}")
    return kinds


def distractor_count(text: str) -> tuple[int, int]:
    """Parse ``--distractors``: ``4`` or ``3-6``."""
    lo, sep, hi = text.partition("-")
    if not (lo.isdigit() and (not sep or hi.isdigit())) or int(hi or lo) < int(lo):
        raise argparse.ArgumentTypeError(f"'{text}': a count N or a range LO-HI, e.g. 4 or 3-6")
    return int(lo), int(hi or lo)


def with_distractors(spec: dict[str, Any], count: tuple[int, int], own_kind: Any) -> dict[str, Any]:
    """Return the scene spec with ``count`` seeded distractors from DISTRACTOR_KINDS (not ``own_kind``)
    instead of its own; the layout draws how many, which and where from each run's seed."""
    kinds = [k for k in DISTRACTOR_KINDS if k != own_kind]
    # medium clutter (3 cm gaps) as in the pick_distractors scene, unless the scene says
    return {**spec, "distractors": {"count": list(count), "kinds": kinds}, "clutter": spec.get("clutter", "medium")}


def distractor_scene(scene: str | None, count: tuple[int, int], own_kind: Any, out_dir: Path) -> Path:
    """Write a scene with ``count`` distractors to a file: ``scene``'s objects (a name or file), or
    without one the built-in object ``own_kind`` alone; either way with no distractors of its own.

    Raises:
        UsageError: no scene, and ``own_kind`` is not a built-in object.
    """
    from frida_bt.backends.sim.objects import FILE_KINDS, LIBRARY
    from frida_bt.backends.sim.scenes import load_spec

    if scene is None:
        if own_kind not in LIBRARY:
            raise UsageError(f"--distractors: object={own_kind} is not a built-in object to place among them; "
                             f"give --scene FILE with it (built-in: {', '.join(LIBRARY)})")
        spec = {"name": str(own_kind), "objects": [{"kind": own_kind}], "target": own_kind}
    else:
        spec = load_spec(scene)
    for entry in spec.get("objects") or []:  # a file object's relative path is relative to its scene
        if entry.get("kind") in FILE_KINDS and scene and Path(scene).is_file():
            entry["path"] = str((Path(scene).resolve().parent / entry["path"]).resolve())
    path = out_dir / f"{spec.get('name', 'scene')}_distractors.yaml"
    path.write_text(yaml.safe_dump(with_distractors(spec, count, own_kind), sort_keys=False))
    return path


def _data_dir() -> str:
    from frida_bt.backends.sim.robot import pybullet_data_path

    return str(Path(pybullet_data_path()))


def data_relative(text: str) -> str:
    """``text`` with pybullet's data directory written as ``pybullet_data:`` (a bench's JSON is shared)."""
    return text.replace(_data_dir() + os.sep, DATA_PREFIX)


def object_files(pattern: str) -> list[Path]:
    """Return the files ``pattern`` matches, sorted; UsageError when there are none."""
    if pattern.startswith(DATA_PREFIX):
        pattern = str(Path(_data_dir()) / pattern[len(DATA_PREFIX):])
    files = sorted(Path(p) for p in glob.glob(pattern) if p.lower().endswith((".urdf", ".obj")))
    if not files:
        raise UsageError(f"--objects {pattern}: no .urdf or .obj file matches; "
                         "quote the glob so the shell leaves it to the bench: --objects 'dir/*/*.urdf'")
    return files


def width(spec: Any) -> float:
    """Return the least width across the pads of any part of the object that can lie between them, over
    all orientations, metres (see :func:`meshes.grip_width`): the whole object need not fit, as a grasp
    of a narrow end or edge shows."""
    import numpy as np

    from frida_bt.backends.sim.meshes import grip_width, hull_points

    src = spec.source
    return grip_width(np.asarray(hull_points(src.kind, src.path, src.scale)), PAD_LENGTH)


def _scene_for(file: Path, label: str, base: dict[str, Any], out_dir: Path,
               distractors: tuple[int, int] | None = None) -> Path:
    kind = "urdf" if file.suffix.lower() == ".urdf" else "mesh"
    return _alone(base, {"kind": kind, "path": str(file.resolve()), "label": label}, label, out_dir,
                  distractors, None)


def _alone(base: dict[str, Any], entry: dict[str, Any], label: str, out_dir: Path,
           distractors: tuple[int, int] | None, own_kind: str | None) -> Path:
    # base's table and area with one object (among distractors, none of own_kind), written to a file
    spec = {k: v for k, v in base.items() if k not in ("objects", "target", "particles", "distractors")}
    spec.update(name=label, objects=[entry], target=label)
    if distractors is not None:
        spec = with_distractors(spec, distractors, own_kind)
    path = out_dir / f"{label}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def reference_scenes(kinds: tuple[str, ...], base: dict[str, Any], out_dir: Path,
                     distractors: tuple[int, int] | None = None) -> dict[str, Path]:
    """Write one scene per built-in object kind, laid out as the object set's scenes: {kind: scene}."""
    out_dir.mkdir(exist_ok=True)
    return {kind: _alone(base, {"kind": kind}, kind, out_dir, distractors, kind) for kind in kinds}


def interleave(main: list[Any], spread: list[Any]) -> list[Any]:
    """Return ``main`` with ``spread`` evenly among it: the reference runs take turns with the object
    runs, so that a shared machine's load weighs on both alike (at the end, they ran on another box)."""
    out: list[Any] = []
    for i, item in enumerate(main):
        out.append(item)
        while len(out) - i - 1 < len(spread) * (i + 1) // len(main):
            out.append(spread[len(out) - i - 1])
    return out + spread[len(out) - len(main):] if main else list(spread)


def compute_figures(objects: list[dict[str, Any]], reference: list[dict[str, Any]]) -> dict[str, Any]:
    """Return the median compute per pick (wall ms outside physics: perception, grasps, IK, planning,
    ticking) of the object set's runs and of the built-in reference's, and their ratio; the same over
    successful picks alone (a failed pick's retries make it dearer whatever the object)."""
    def p50(runs: list[dict[str, Any]]) -> float | None:
        ms = sorted(r["compute_ms"] for r in runs if "compute_ms" in r)
        return round(statistics.median(ms), 1) if ms else None

    def ratio(a: float | None, b: float | None) -> float | None:
        return round(a / b, 3) if a is not None and b else None

    ok = [r for r in objects if r["status"] == "SUCCESS"]
    ref_ok = [r for r in reference if r["status"] == "SUCCESS"]
    out = {"compute_p50_ms": p50(objects), "reference_compute_p50_ms": p50(reference),
           "compute_success_p50_ms": p50(ok), "reference_compute_success_p50_ms": p50(ref_ok)}
    out["compute_ratio"] = ratio(out["compute_p50_ms"], out["reference_compute_p50_ms"])
    out["compute_success_ratio"] = ratio(out["compute_success_p50_ms"], out["reference_compute_success_p50_ms"])
    return out


def labels(files: list[Path]) -> list[str]:
    """Return a detector label per file: ``obj_<stem>``, with the folder too where stems repeat."""
    stems = Counter(f.stem for f in files)
    return [f"obj_{f.stem}" if stems[f.stem] == 1 else f"obj_{f.parent.name}_{f.stem}" for f in files]


def prepare(files: list[Path], base: dict[str, Any], out_dir: Path, distractors: tuple[int, int] | None = None
            ) -> tuple[dict[str, Path], dict[str, float], dict[str, str]]:
    """Write one scene per object (among ``distractors`` built-in ones when given); return {label: scene}
    of the usable ones, their least widths, and {label: why} of the files the scene checker refuses."""
    from frida_bt.backends.sim.objects import object_spec
    from frida_bt.backends.sim.scenes import load_spec

    scenes, widths, unusable = {}, {}, {}
    for file, label in zip(files, labels(files)):
        path = _scene_for(file, label, base, out_dir, distractors)
        try:
            spec = load_spec(path)
        except UsageError as e:
            unusable[label] = data_relative(str(e).split("\n")[0].split(": ", 1)[-1])
            continue
        scenes[label] = path
        widths[label] = round(width(object_spec(spec["objects"][0])), 4)
    return scenes, widths, unusable


def summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Return the success rate, Wilson interval, clean rate and failure taxonomy of some runs."""
    done = [r for r in runs if r["status"] != LAYOUT_FAILED]
    ok = sum(r["status"] == "SUCCESS" for r in done)
    low, high = wilson(ok, len(done))
    return {"scenes": len(done), "successes": ok, "success_rate": round(ok / len(done), 4) if done else 0.0,
            "wilson_low": round(low, 4), "wilson_high": round(high, 4), **clean_rate(done),
            "failures": dict(sorted(Counter(r["code"] for r in done if r["code"]).items())),
            "layout_failed": len(runs) - len(done)}


def run_objects(args: argparse.Namespace, params: dict[str, Any], backend: str) -> dict[str, Any]:
    """Run the object-set bench (see the module doc) and return its JSON line."""
    from rich.console import Console
    from rich.progress import Progress

    from frida_bt.backends.sim.scenes import load_spec

    if args.scenes_per_object < 1 or args.reference_scenes < 1:
        raise UsageError(f"--scenes-per-object {args.scenes_per_object}, --reference-scenes {args.reference_scenes}: "
                         "at least 1 each (e.g. --scenes-per-object 5)")
    files = object_files(args.objects)
    base = load_spec(args.scene or "empty")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="frida_bt_objects_") as tmp:
        scenes, widths, unusable = prepare(files, base, Path(tmp), args.distractors)
        references = reference_scenes(args.reference, base, Path(tmp) / "reference", args.distractors) \
            if args.reference else {}
        specs = {label: scene_for_workers(path) for label, path in {**scenes, **references}.items()}
        search_path = tuple(portable(d) or d for d in args.include_dirs)
        def job(label: str, j: int) -> tuple[str, tuple[Any, ...]]:
            return label, (portable(args.tree), {**params, "object": label}, backend, args.seed + j, args.inject,
                           args.max_sim_time, specs[label], search_path)

        jobs = interleave([job(s, j) for s in scenes for j in range(args.scenes_per_object)],
                          [job(k, j) for k in references for j in range(args.reference_scenes)])
        runs: dict[str, list[dict[str, Any]]] = {label: [] for label in specs}
        with Progress(console=Console(stderr=True), transient=False) as bar:
            task = bar.add_task(f"{Path(args.tree).name} x{len(jobs)}", total=len(jobs))
            done = run_jobs(one_run, [job for _, job in jobs], workers=args.workers, ray=args.ray,
                            advance=lambda: bar.advance(task))
        for (label, _), result in zip(jobs, done):
            runs[label].append({"object": label, **result})
    if args.runs_out:
        write_runs(Path(args.runs_out), [r for label in specs for r in sorted(runs[label], key=lambda r: r["seed"])])
    graspable = [label for label in scenes if widths[label] <= OPENING]
    held_apart = [label for label in scenes if widths[label] > OPENING]
    per_object = {label: {**summary(sorted(runs[label], key=lambda r: r["seed"])),
                          "min_width_mm": round(1000 * widths[label], 1),
                          "graspable": label in graspable} for label in scenes}
    reference = [r for kind in references for r in runs[kind]]
    return {"bench": "objects", "tree": str(args.tree), "params": {k: str(v) for k, v in params.items()},
            "objects": args.objects, "scene": args.scene, "seed": args.seed,
            "scenes_per_object": args.scenes_per_object, "workers": args.workers,
            **({"ray": args.ray} if args.ray is not None else {}),
            **({"distractors": list(args.distractors)} if args.distractors is not None else {}),
            "gripper_opening_mm": round(1000 * OPENING, 1), "files": len(files),
            "pooled": summary([r for label in graspable for r in runs[label]]),
            **compute_figures([r for label in graspable for r in runs[label]], reference),
            "reference": {"objects": list(references), "scenes_per_object": args.reference_scenes,
                          **(summary(reference) if reference else {})},
            "ungraspable": {"objects": held_apart, **summary([r for label in held_apart for r in runs[label]])},
            "unusable": unusable, "per_object": per_object, "wall_s": round(time.perf_counter() - t0, 3)}
