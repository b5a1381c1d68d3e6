"""The ``frida-bt`` command line: run, validate, render, list, bench, scene, trace.

A thin layer over :mod:`frida_bt.runtime` and :mod:`frida_bt.trees`.  Exit
codes: 0 success, 1 the task failed, 2 bad input (a tree file, params, flags,
an unknown backend or scene).  Every :class:`FridaError` is printed as its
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
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import typer
from rich.console import Console

from frida_bt.errors import FridaError, Problem, UsageError

app = typer.Typer(
    name="frida-bt", no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False,
    help="FRIDA's manipulation tasks as YAML behaviour trees: run, check, draw and benchmark them.",
)
trace_app = typer.Typer(no_args_is_help=True, help="Read JSONL traces written by `run --trace`.")
app.add_typer(trace_app, name="trace")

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
        app(args=argv, prog_name="frida-bt", standalone_mode=False)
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
    return _finish(EXIT_OK, argv)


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
    backend: str = typer.Option(None, "--backend", "-b", help="sim | fake (default: sim once it exists)."),
    seed: int = typer.Option(0, "--seed", help="Seeds the scene and every random choice."),
    scene: str = typer.Option(None, "--scene", help="Sim scene name or YAML file."),
    json_out: str = typer.Option(None, "--json", help="Write the result as JSON to PATH, or '-' for stdout only."),
    trace: Path = typer.Option(None, "--trace", help="Write a JSONL trace, one record per tick."),
    record: Path = typer.Option(None, "--record", help="Write a rerun recording (.rrd)."),
    gui: bool = typer.Option(False, "--gui", help="Open the physics window (sim)."),
    realtime: bool = typer.Option(False, "--realtime", help="Pace sim time to the wall clock."),
    inject: str = typer.Option(None, "--inject", help="Failure-injection script for the fake backend."),
    max_sim_time: float = typer.Option(600.0, "--max-sim-time", help="Fail with TIMEOUT after this many sim seconds."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No live tree, just the result."),
) -> None:
    """Run a tree once and print the live tree, then the result."""
    from frida_bt import runtime
    from frida_bt.cli_view import LiveTree, print_result

    search_path = include_dirs or []
    typed = _tree_params(tree, params or [], search_path)
    name = _backend_name(backend)
    screen = err if json_out == "-" else out
    live = LiveTree(screen, enabled=not quiet)
    with _stdout_is_stderr(json_out == "-"), live:
        result = runtime.run(tree, typed, backends=name, seed=seed, scene=scene, trace=trace, record=record,
                             gui=gui, realtime=realtime, inject=inject, max_sim_time=max_sim_time,
                             on_tick=live.update, search_path=search_path)
    data = result.to_json()
    if json_out == "-":
        sys.stdout.write(json.dumps(data, indent=2) + "\n")
    else:
        if json_out:
            Path(json_out).write_text(json.dumps(data, indent=2) + "\n")
        print_result(screen, result)
    _exit(result.exit_code)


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
    from frida_bt.errors import TreeConfigError
    from frida_bt.trees.loader import load_spec_problems

    _check_tree_file(tree)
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
) -> None:
    """Draw a tree (no backends needed)."""
    from frida_bt.trees.outline import View
    from frida_bt.trees.render import render as render_tree

    if fmt not in FORMATS:
        raise UsageError(f"unknown format '{fmt}'; known: {', '.join(FORMATS)}")
    _check_tree_file(tree)
    view = View(depth=depth, collapse_includes=collapse, details=details)
    drawn = render_tree(tree, fmt, search_path=include_dirs or [], view=view)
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
    seed: int = typer.Option(0, "--seed"),
    snapshot: Path = typer.Option(None, "--snapshot", help="Write a camera image (PNG)."),
    json_out: str = typer.Option(None, "--json", help="Write the scene description as JSON to PATH or '-'."),
) -> None:
    """Build a sim scene and describe it (objects, poses), optionally with a snapshot."""
    import importlib
    import importlib.util

    module = "frida_bt.backends.sim.snapshot"
    if importlib.util.find_spec(module) is None:
        raise UsageError(f"scenes need the sim backend, which is not available yet (no module {module})")
    with _stdout_is_stderr(json_out == "-"):
        data = importlib.import_module(module).snapshot(name, seed=seed, png=snapshot)
    text = json.dumps(data, indent=2) + "\n"
    if json_out == "-":
        sys.stdout.write(text)
    else:
        if json_out:
            Path(json_out).write_text(text)
        out.print(text, markup=False)


@trace_app.command("show")
def trace_show(
    path: Path = typer.Argument(..., help="A .jsonl trace from `run --trace`."),
    ticks: bool = typer.Option(False, "--ticks", help="Also list each tick's writes, calls and feedback."),
    every_node: bool = typer.Option(False, "--all", help="List every node of subtrees that never ticked."),
) -> None:
    """Render a trace back into a tree timeline (R@3 = RUNNING from tick 3)."""
    from frida_bt.trace import read_trace, render_timeline

    if not path.exists():
        raise UsageError(f"{path}: no such trace file")
    try:
        records = read_trace(path)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise UsageError(f"{path}: not a JSONL trace ({e})") from None
    sys.stdout.write(render_timeline(records, ticks=ticks, every_node=every_node))


if __name__ == "__main__":  # pragma: no cover
    main()
