#!/usr/bin/env python3
"""Render a tree file: ``python tools/render_tree.py trees/pick.yaml --format mermaid [--out FILE] [k=v ...]``.

A thin script over :func:`frida_bt.trees.render` (the same function as
``frida-bt render``); no backends are needed.  Required params without a
value are drawn as placeholders.  Exit code 2 on a bad tree or flag.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from frida_bt.errors import FridaError
from frida_bt.trees import FORMATS, build_tree, load_spec, parse_cli_params, render
from frida_bt.trees.render import placeholder_params


def main(argv: list[str] | None = None) -> int:
    """Parse the flags, render, and write to --out or stdout."""
    parser = argparse.ArgumentParser(description="Render a frida_bt tree file.")
    parser.add_argument("tree", type=Path, help="tree file, e.g. trees/pick.yaml")
    parser.add_argument("params", nargs="*", help="tree params k=v (missing required ones become placeholders)")
    parser.add_argument("--format", "-f", default="unicode", choices=FORMATS, help="output format")
    parser.add_argument("--out", "-o", type=Path, help="write here instead of stdout (required for svg/png)")
    parser.add_argument("--search-path", "-I", type=Path, action="append", default=[],
                        help="extra directory for includes (repeatable)")
    args = parser.parse_args(argv)
    try:
        spec = load_spec(args.tree, search_path=args.search_path)
        params = {**placeholder_params(spec), **parse_cli_params(spec, args.params)}
        drawn = render(build_tree(spec, params, namespace=f"/frida/render/{spec.name}"), args.format)
    except FridaError as e:
        print(e, file=sys.stderr)
        return 2
    if args.out is not None:
        if isinstance(drawn, bytes):
            args.out.write_bytes(drawn)
        else:
            args.out.write_text(drawn)
    elif isinstance(drawn, bytes):
        print(f"--format {args.format} is binary: give --out FILE", file=sys.stderr)
        return 2
    else:
        sys.stdout.write(drawn if drawn.endswith("\n") else drawn + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
