"""The ``frida-bt`` command line: run, validate, render, list, bench, scene, trace.

A thin layer over :mod:`frida_bt.runtime` and :mod:`frida_bt.trees`.  Exit
codes: 0 success, 1 the task failed, 2 bad input (a tree file, params, flags,
an unknown backend or scene), 128 + the signal for a run stopped by one (130 on
Ctrl-C/SIGINT, 143 on SIGTERM): the arm is stopped and the partial result,
status CANCELED, is still written to ``--json`` and ``--trace``.  Every :class:`FridaError` is printed as its
message (tree problems with ``file:line:col``) and exits 2, never as a
traceback; typer's own usage errors also exit 2.

typer gives typed options and ``--help`` from the signatures below; rich
draws the live tree, tables and progress bars.  Both are light (no heavy
library loads before a command needs it), so ``frida-bt validate`` stays fast.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import typer
from rich.console import Console

from frida_bt.errors import FridaError, Problem, UsageError
from frida_bt.result import CANCELED

app = typer.Typer(
    name="frida-bt", no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False,
    help="FRIDA's manipulation tasks as YAML behaviour trees: run, check, draw and benchmark them.",
)
trace_app = typer.Typer(no_args_is_help=True, help="Read JSONL traces written by `run --trace`.")
app.add_typer(trace_app, name="trace")
serve_app = typer.Typer(no_args_is_help=True, help="Serve FRIDA's ROS 2 endpoints (needs the ros2 extra; docs/ros2.md).")
app.add_typer(serve_app, name="serve")

out = Console(highlight=False, soft_wrap=True)
err = Console(stderr=True, highlight=False, soft_wrap=True)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2

INCLUDE_DIRS_HELP = ("Also search this directory for included trees (repeatable); an include resolves beside "
                     "its including file first.  Packaged trees are frida:<file>, e.g. frida:pick.yaml.")


def _include_dirs() -> Any:
    return typer.Option(None, "-I", "--include-dir", metavar="DIR", help=INCLUDE_DIRS_HELP)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; return (and, as a console script, exit with) the exit code."""
    try:
        code = app(args=argv, prog_name="frida-bt", standalone_mode=False)
    except FridaError as e:
        _print_error(e)
        return _finish(EXIT_BAD_INPUT, argv)
    except SystemExit as e:
        return _finish(int(e.code or 0) if not isinstance(e.code, str) else EXIT_BAD_INPUT, argv)
    except typer.Abort:
        err.print("aborted")
        return _finish(130, argv)
    except typer.TyperException as e:  # typer's (vendored click's) usage errors, in non-standalone mode
        show = getattr(e, "show", None)
        if show is not None:
            show(file=sys.stderr)
        else:
            err.print(f"error: {e}", markup=False)
        return _finish(int(getattr(e, "exit_code", EXIT_BAD_INPUT) or EXIT_BAD_INPUT), argv)
    except KeyboardInterrupt:  # a second Ctrl-C while a canceled run was still stopping
        err.print("interrupted")
        return _finish(128 + signal.SIGINT, argv)
    # click returns the code of an Exit it caught (typer's Abort on Ctrl-C is Exit(130)) instead of raising it
    return _finish(code if isinstance(code, int) else EXIT_OK, argv)


def _print_error(e: FridaError | Problem) -> None:
    """Print ``error: `` before each problem (a TreeConfigError lists several), as validate does."""
    for problem in getattr(e, "problems", None) or [e]:
        err.print(f"error: {problem}", markup=False)


def _finish(code: int, argv: list[str] | None) -> int:
    if argv is None:  # as a console script
        raise SystemExit(code)
    return code


def _exit(code: int) -> None:
    raise SystemExit(code)


# --------------------------------------------------------------------------- run


@app.command(context_settings={"help_option_names": ["-h", "--help"]})
def run(
    tree: Path = typer.Argument(..., help="Tree file, e.g. trees/pick.yaml, or a packaged tree: frida:pick.yaml."),
    params: list[str] = typer.Argument(None, help="Tree params as k=v (object=bottle attempts=3)."),
    include_dirs: list[Path] = _include_dirs(),
    backend: str = typer.Option(None, "--backend", "-b", help="sim (default) | fake | ros2 (FRIDA's nodes, or frida-bt serve sim)."),
    seed: int = typer.Option(0, "--seed", help="Seeds the scene and every random choice (0..2**32-1)."),
    scene: str = typer.Option(None, "--scene", help="Sim scene name or YAML file."),
    json_out: str = typer.Option(None, "--json", help="Write the result as JSON to PATH, or '-' for stdout only."),
    trace: Path = typer.Option(None, "--trace", help="Write a JSONL trace, one record per tick."),
    record: Path = typer.Option(None, "--record", help="Write a rerun recording (.rrd)."),
    gui: bool = typer.Option(False, "--gui", help="Open the physics window (sim)."),
    realtime: bool = typer.Option(False, "--realtime", help="Pace sim time to the wall clock."),
    inject: str = typer.Option(None, "--inject", help="Failure-injection script for the fake backend."),
    max_sim_time: float = typer.Option(600.0, "--max-sim-time", help="Fail with TIMEOUT after this many sim seconds."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No live view, just the result."),
    live_mode: str = typer.Option("branch", "--live", help="branch: the running branch, failures, progress "
                                  "(fits 40 lines) | full: the whole tree."),
) -> None:
    """Run a tree once and print the live view, then the result."""
    from frida_bt import runtime
    from frida_bt.cli_checks import check_max_sim_time, check_output, check_seed
    from frida_bt.cli_view import LIVE_MODES, LiveTree, print_result
    from frida_bt.run_options import RunOptions

    if live_mode not in LIVE_MODES:
        raise UsageError(f"unknown --live '{live_mode}'; known: {', '.join(LIVE_MODES)}")
    check_seed(seed)
    check_max_sim_time(max_sim_time)
    for path, flag in ((json_out, "--json"), (trace, "--trace"), (record, "--record")):
        check_output(path, flag)
    options = RunOptions(backends=_backend_name(backend), seed=seed, scene=scene, trace=trace, record=record,
                         gui=gui, realtime=realtime, inject=inject, max_sim_time=max_sim_time,
                         search_path=tuple(include_dirs or ()))
    typed = _tree_params(tree, params or [], include_dirs or [])
    screen = err if json_out == "-" else out
    live = LiveTree(screen, enabled=not quiet, mode=live_mode)
    with _stdout_is_stderr(json_out == "-"), live, _cancel_on_signals() as stop:
        result = runtime.run(tree, typed, options, on_tick=live.update, cancel=stop.event)
    data = result.to_json()
    if json_out == "-":
        sys.stdout.write(json.dumps(data, indent=2) + "\n")
    else:
        if json_out:
            _write_result(Path(json_out), json.dumps(data, indent=2) + "\n")
        print_result(screen, result)
    _exit(128 + stop.signum if stop.signum and result.status == CANCELED else result.exit_code)


def _write_result(path: Path, text: str) -> None:
    """Write the result; if the file cannot take it after all, print it rather than lose it."""
    try:
        path.write_text(text)
    except OSError as e:
        sys.stdout.write(text)
        raise UsageError(f"--json {path}: could not write the result ({e.strerror}); it was printed instead") from None


class _Stop:
    """Set by the first SIGINT or SIGTERM of a run: the tick loop sees ``event`` and stops the run safely."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.signum = 0

    def handle(self, signum: int, _frame: Any) -> None:
        if self.event.is_set():  # asked twice: stop waiting for the safe stop
            raise KeyboardInterrupt
        self.signum = signum
        self.event.set()


@contextlib.contextmanager
def _cancel_on_signals() -> Iterator[_Stop]:
    """Turn SIGINT and SIGTERM into a cancel of the run (in the main thread; elsewhere they stay as they are)."""
    stop = _Stop()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    saved = {s: signal.signal(s, stop.handle) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def _stdout_is_stderr(active: bool) -> Iterator[None]:
    """Send everything written to fd 1 (C libraries too: pybullet prints its build time) to stderr."""
    if not active:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _tree_params(tree: Path, args: list[str], search_path: list[Path]) -> dict[str, Any]:
    """Parse k=v args against the tree's header; a broken tree raises TreeConfigError with every
    problem ``validate`` reports, not only the loader's."""
    from frida_bt import trees
    from frida_bt.cli_checks import check_param_args
    from frida_bt.errors import TreeConfigError
    from frida_bt.trees.loader import load_spec_problems

    _check_tree_file(tree)
    check_param_args(args)
    spec, problems = load_spec_problems(tree, search_path)
    if problems or spec is None:
        raise TreeConfigError(trees.validate_file(tree, search_path=search_path))
    return trees.parse_cli_params(spec, args)


def _check_tree_file(tree: Path) -> None:
    from frida_bt.trees.paths import is_packaged, packaged_names, tree_file

    if tree_file(tree).is_file():
        return
    if is_packaged(tree):
        raise UsageError(f"{tree}: no such packaged tree; packaged: {', '.join(packaged_names())}")
    raise UsageError(f"{tree}: no such tree file")


def _backend_name(name: str | None) -> str:
    from frida_bt.backends import resolve_backend

    chosen, note = resolve_backend(name)
    if note:
        err.print(note, markup=False)
    return chosen


# --------------------------------------------------------------------------- validate, render, list


@app.command()
def validate(trees_: list[Path] = typer.Argument(..., metavar="TREE...", help="Tree files to check."),
             include_dirs: list[Path] = _include_dirs()) -> None:
    """Check tree files without running them: names, params, types, wiring, includes."""
    from frida_bt import trees

    bad = 0
    for path in trees_:
        try:
            _check_tree_file(path)
            problems: list[Any] = trees.validate_file(path, search_path=include_dirs or [])
        except FridaError as e:
            problems = [e]
        if problems:
            bad += 1
            for p in problems:
                _print_error(p)
        else:
            out.print(f"ok: {path}", markup=False)
    _exit(EXIT_BAD_INPUT if bad else EXIT_OK)


FORMATS = ("unicode", "ascii", "dot", "mermaid", "svg", "png", "dataflow")


@app.command()
def render(
    tree: Path = typer.Argument(..., help="Tree file, or a packaged tree: frida:pick.yaml."),
    fmt: str = typer.Option("unicode", "--format", "-f",
                            help="unicode | ascii | dot | mermaid | svg | png | dataflow (who writes, who reads)."),
    out_file: Path = typer.Option(None, "--out", "-o", help="Write here instead of stdout (required for png)."),
    include_dirs: list[Path] = _include_dirs(),
    depth: int = typer.Option(None, "--depth", min=1, help="Fold what lies deeper than N levels into one box."),
    collapse: bool = typer.Option(False, "--collapse-includes", help="Draw each included tree as one box."),
    details: bool = typer.Option(False, "--details", help="Leaves with their params and the keys they read/write."),
    trace: Path = typer.Option(None, "--trace", help="Draw the path a run of this tree took: its trace (.jsonl)."),
) -> None:
    """Draw a tree (no backends needed); with --trace, the path a run took through it."""
    from frida_bt.trees.outline import View
    from frida_bt.trees.render import render as render_tree

    if fmt not in FORMATS:
        raise UsageError(f"unknown format '{fmt}'; known: {', '.join(FORMATS)}")
    _check_tree_file(tree)
    view = View(depth=depth, collapse_includes=collapse, details=details)
    statuses = None if trace is None else _run_statuses(tree, trace, include_dirs or [])
    colour = statuses is not None and out_file is None and sys.stdout.isatty()
    drawn = render_tree(tree, fmt, search_path=include_dirs or [], view=view, statuses=statuses, colour=colour)
    if out_file is not None:
        if isinstance(drawn, bytes):
            out_file.write_bytes(drawn)
        else:
            out_file.write_text(drawn if drawn.endswith("\n") else drawn + "\n")
        err.print(f"wrote {out_file}", markup=False)
    elif isinstance(drawn, bytes):
        raise UsageError(f"--format {fmt} is binary: give --out FILE")
    else:
        sys.stdout.write(drawn if drawn.endswith("\n") else drawn + "\n")


def _run_statuses(tree: Path, trace: Path, include_dirs: list[Path]) -> dict[str, str]:
    """The last status of each node in ``trace``, checked to be a run of ``tree``."""
    from frida_bt.executed import executed_statuses
    from frida_bt.trace import node_paths
    from frida_bt.trees.render import load_for_render

    root = load_for_render(tree, search_path=include_dirs)
    return executed_statuses(trace, root.spec.name, list(node_paths(root).values()))


@app.command("list")
def list_behaviours(json_out: bool = typer.Option(False, "--json", help="Print JSON instead of text.")) -> None:
    """List every behaviour: params (type, default, doc), inputs, outputs, resources."""
    from frida_bt.cli_view import behaviour_catalog, print_catalog

    catalog = behaviour_catalog()
    if json_out:
        sys.stdout.write(json.dumps(catalog, indent=2) + "\n")
    else:
        print_catalog(out, catalog)


# --------------------------------------------------------------------------- bench, scene, trace


@app.command(context_settings={"allow_extra_args": True, "ignore_unknown_options": True,
                               "help_option_names": []})
def bench(ctx: typer.Context, target: str = typer.Argument(..., metavar="NAME|TREE")) -> None:
    """Benchmark a component (tick, perception, grasp, ik, plan, ...) or a tree over seeded scenes.

    Everything after NAME|TREE goes to the bench; `frida-bt bench NAME --help` lists its flags.
    """
    from frida_bt.bench import main as bench_main

    _exit(bench_main([target, *ctx.args]))


@app.command()
def scene(
    name: str = typer.Argument(..., help="Scene name or YAML file."),
    seed: int = typer.Option(0, "--seed", help="Seeds the layout (0..2**32-1)."),
    snapshot: Path = typer.Option(None, "--snapshot", help="Write a camera image (PNG)."),
    json_out: str = typer.Option(None, "--json", help="Write the scene description as JSON to PATH or '-'."),
) -> None:
    """Build a sim scene and describe it (objects, poses), optionally with a snapshot."""
    import importlib
    import importlib.util

    from frida_bt.cli_checks import check_output, check_seed

    check_seed(seed)
    check_output(snapshot, "--snapshot")
    check_output(json_out, "--json")
    module = "frida_bt.backends.sim.snapshot"
    if importlib.util.find_spec("frida_bt.backends.sim.scenes") is not None:
        importlib.import_module("frida_bt.backends.sim.scenes").load_spec(name)  # located problems, before pybullet
    if importlib.util.find_spec(module) is None:
        raise UsageError(f"scenes need the sim backend, which is not available yet (no module {module})")
    with _stdout_is_stderr(json_out == "-"):
        data = importlib.import_module(module).snapshot(name, seed=seed, png=snapshot)
    text = json.dumps(data, indent=2) + "\n"
    if json_out == "-":
        sys.stdout.write(text)
    else:
        if json_out:
            _write_result(Path(json_out), text)
        out.print(text, markup=False)


@app.command("frame")
def recording_frame(
    rrd: Path = typer.Argument(..., help="A recording from `run --record` (sim backend)."),
    png: Path = typer.Argument(..., help="Where to write the still (.png)."),
    at: float = typer.Option(None, "--at", help="Sim time, seconds (default: the last grasp search)."),
) -> None:
    """Draw a still of a recording: the camera frame with the cluster, the grasps and the planned paths."""
    from frida_bt.cli_checks import check_output

    if not rrd.is_file():
        raise UsageError(f"{rrd}: no such recording; hint: make one with frida-bt run TREE --record {rrd}")
    check_output(png, "PNG")
    from frida_bt.recording_frame import render_frame

    try:
        drawn = render_frame(rrd, png, at)
    except ValueError as e:  # a recording without a camera frame (not the sim), or a time before any
        raise UsageError(f"{e}; hint: record a run on the sim backend") from None
    out.print(f"wrote {png}: " + ", ".join(f"{k} {v}" for k, v in drawn.items()), markup=False)


@app.command("replay")
def replay_trace(trace: Path = typer.Argument(..., help="A .jsonl trace from `run --trace`.")) -> None:
    """Run again what a trace records: exit 0 if the new trace matches, 1 naming the first difference, 2 if it can't."""
    from frida_bt.replay import replay

    records = _read_trace_file(trace)
    with _stdout_is_stderr(True):  # the sim's C libraries print to fd 1; the verdict is the output
        done = replay(trace, records)
    start, end = records[0], done.records[-1]
    what = f"{start['tree']} on {start['backend']}, seed {start['seed']}" + \
        (f", inject {start['inject']}" if start.get("inject") else "")
    failure = end.get("failure") or {}
    outcome = f"{end.get('status')}" + (f" {failure['code']} at {failure['node']}" if failure else "")
    if done.matches:
        out.print(f"replay of {trace} ({what}): matches the recorded trace, {len(records)} records; "
                  f"{outcome} after {end.get('ticks')} ticks, as recorded", markup=False)
        _exit(EXIT_OK)
    out.print(f"replay of {trace} ({what}): differs from the recorded trace", markup=False)
    out.print(str(done.difference), markup=False)
    out.print(f"the replay ended {outcome} after {end.get('ticks')} ticks", markup=False)
    _exit(EXIT_FAILED)


def _read_trace_file(path: Path) -> list[dict[str, Any]]:
    from frida_bt.trace import read_trace

    if not path.exists():
        raise UsageError(f"{path}: no such trace file")
    try:
        return read_trace(path)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise UsageError(f"{path}: not a JSONL trace ({e})") from None


@trace_app.command("show")
def trace_show(
    path: Path = typer.Argument(..., help="A .jsonl trace from `run --trace`."),
    ticks: bool = typer.Option(False, "--ticks", help="Also list each tick's writes, calls and feedback."),
    every_node: bool = typer.Option(False, "--all", help="List every node of subtrees that never ticked."),
    failed: bool = typer.Option(False, "--failed", help="Only the failure chain, with its evidence."),
) -> None:
    """Render a trace back into a tree timeline (R@3 = RUNNING from tick 3, S@1..9 = SUCCESS on ticks 1 to 9)."""
    from frida_bt.failure_chain import render_failure_chain
    from frida_bt.trace import read_trace, render_timeline

    if not path.exists():
        raise UsageError(f"{path}: no such trace file")
    try:
        records = read_trace(path)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise UsageError(f"{path}: not a JSONL trace ({e})") from None
    if not records:
        raise UsageError(f"{path}: the trace is empty (no records); hint: write one with `frida-bt run ... --trace FILE`")
    if failed:
        sys.stdout.write(render_failure_chain(records))
    else:
        sys.stdout.write(render_timeline(records, ticks=ticks, every_node=every_node))


# --------------------------------------------------------------------------- serve


@serve_app.command("sim")
def serve_sim(
    scene: str = typer.Option("default", "--scene", help="Sim scene name or YAML file."),
    seed: int = typer.Option(0, "--seed", help="Seeds the scene and every random choice (0..2**32-1)."),
    realtime: bool = typer.Option(False, "--realtime", help="Pace physics to the wall clock (default: as fast as it runs)."),
) -> None:
    """Serve the simulated FRIDA as FRIDA's lower nodes (motion, gripper, perception, grasps, /clock)."""
    from frida_bt.cli_checks import check_seed
    from frida_bt.serve import ros, sim_node

    check_seed(seed)
    ros.configure_logging()
    _exit(sim_node.serve(scene=scene, seed=seed, realtime=realtime))


@serve_app.command("manipulation")
def serve_manipulation(
    backend: str = typer.Option("sim", "--backend", "-b", help="sim (trees in this process) | ros2 (drive FRIDA's nodes)."),
    seed: int = typer.Option(0, "--seed", help="Seeds the backends (and the sim scene)."),
    scene: str = typer.Option(None, "--scene", help="Sim scene name or YAML file (--backend sim)."),
    trees_dir: Path = typer.Option(None, "--trees", help="Directory of manipulation.yaml and go_to_hand.yaml."),
) -> None:
    """Serve FRIDA's ManipulationAction and GoToHand (a drop-in for manipulation_core) with frida_bt's trees."""
    from frida_bt.cli_checks import check_seed
    from frida_bt.serve import manipulation, ros

    check_seed(seed)
    if backend not in ("sim", "ros2"):
        raise UsageError(f"serve manipulation: unknown backend '{backend}'; known: sim, ros2")
    ros.configure_logging()
    _exit(manipulation.serve(backend=backend, seed=seed, scene=scene, trees_dir=trees_dir))


if __name__ == "__main__":  # pragma: no cover
    main()
