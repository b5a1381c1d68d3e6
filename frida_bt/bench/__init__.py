"""Benchmarks: speed and success rates, written as one JSON line.

A bench is a module ``frida_bt.bench.<name>`` with
``add_arguments(parser: argparse.ArgumentParser) -> None`` and
``run(args: argparse.Namespace) -> dict``; the returned dict is the JSON
line.  ``frida-bt bench NAME ... --json PATH|-`` (or ``python -m
frida_bt.bench NAME ...``) dispatches by name; a target ending in ``.yaml``
is the tree bench (:mod:`frida_bt.bench.tree`).  Benches are not tests: the
numbers they report are medians and percentiles, noisy on a shared machine.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys
from pathlib import Path
from typing import Any

from frida_bt.errors import UsageError

NOT_BENCHES = {"tree"}
"""Modules here that are reached by a tree path, not by name."""


def add_tree_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of a bench that runs one tree many times: ``--tree`` (default pick) and its ``k=v`` params."""
    parser.add_argument("--tree", type=Path, default=Path("trees/pick.yaml"))
    parser.add_argument("params", nargs="*", default=["object=bottle"], help="tree params k=v")


def tree_params(args: argparse.Namespace) -> dict[str, Any]:
    """The checked params of ``args.tree`` from ``args.params`` (UsageError, located, when bad)."""
    from frida_bt import trees

    return trees.parse_cli_params(trees.load_spec(args.tree), args.params)


def available() -> list[str]:
    """Return the names of the component benches in this package."""
    names = [m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_")]
    return sorted(n for n in names if n not in NOT_BENCHES)


def _module(target: str) -> tuple[str, Any]:
    if target.endswith((".yaml", ".yml")):
        return "tree", importlib.import_module("frida_bt.bench.tree")
    if target not in available():
        from frida_bt.registry import suggest

        hint = suggest(target, available())
        raise UsageError(f"unknown bench '{target}'" + (f"; {hint}" if hint else "")
                         + f" known: {', '.join(available())}, or a tree file (.yaml)")
    return target, importlib.import_module(f"frida_bt.bench.{target}")


def main(argv: list[str]) -> int:
    """Run the bench ``argv[0]`` with the rest of ``argv`` as its flags; return the exit code."""
    if not argv or argv[0] in ("-h", "--help"):
        print(f"usage: frida-bt bench NAME|TREE [flags] --json PATH|-\nbenches: {', '.join(available())}")
        return 0
    name, module = _module(argv[0])
    parser = argparse.ArgumentParser(prog=f"frida-bt bench {argv[0]}", description=(module.__doc__ or "").strip())
    parser.add_argument("--json", dest="json_out", default="-", metavar="PATH|-",
                        help="where to write the JSON line (default '-': stdout)")
    parser.add_argument("--plot", default=None, metavar="OUT.png|OUT.svg",
                        help="also draw the result: success by seed or object, or the latency distribution")
    rest = argv[1:]
    if name == "tree":
        parser.add_argument("tree", type=Path, help="the tree file")
        rest = [argv[0], *rest]
    module.add_arguments(parser)
    args = parser.parse_args(rest)
    if isinstance(getattr(args, "seed", None), int):
        from frida_bt.cli_checks import check_seed

        check_seed(args.seed)
    from frida_bt.bench._plot import check_plot

    check_plot(args.plot, name)
    data = module.run(args)
    line = json.dumps(data, sort_keys=False)
    if args.json_out == "-":
        sys.stdout.write(line + "\n")
        sys.stdout.flush()
    else:
        Path(args.json_out).parent.mkdir(parents=True, exist_ok=True)
        with open(args.json_out, "a") as f:  # append: one line per bench run
            f.write(line + "\n")
        print(line, file=sys.stderr)
    if args.plot:  # after the line is written: a finished result is never lost to a drawing
        from frida_bt.bench._plot import write_plot

        write_plot(data, args.plot)
    return 0
