"""What the CLI draws: the live tree, the result, the behaviour catalogue.

Kept apart from :mod:`frida_bt.cli` so the command definitions stay a thin,
readable list.  Everything here prints through a rich ``Console`` given by
the caller (stdout, or stderr when stdout carries JSON).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from rich.console import Console
from rich.live import Live
from rich.table import Table
from rich.text import Text

from frida_bt.result import RunResult


QUIET_REDRAW_S = 0.25
"""Wall seconds between redraws while no status changes."""

LIVE_MODES = ("branch", "full")
"""``run --live``: the running branch with failures and progress (fits 40 lines), or the whole tree."""


class LiveTree:
    """The run's live view, redrawn whenever a node's status changes (rich Live).

    ``branch`` (the default) draws :func:`frida_bt.live.render_branch`: a progress line, the
    running branch and the leaves that failed so far, at most 40 lines for every tree; ``full``
    draws the whole tree with statuses.  On a terminal it redraws in place; elsewhere (CI,
    pipes) rich prints only the final frame, so logs get the view once, not once per tick.
    """

    def __init__(self, console: Console, enabled: bool = True, mode: str = "branch") -> None:
        self._console = console
        self._enabled = enabled
        self._mode = mode
        self._live: Live | None = None
        self._progress: Any = None
        self._phases: dict[type, str] = {}
        self._drawn = 0.0

    def __enter__(self) -> LiveTree:
        # The Live display starts with the first tick, so errors raised while the
        # backends are built print cleanly, without a half-drawn frame before them.
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._live is not None:
            self._live.__exit__(*exc)
            self._live = None

    def update(self, view: Any) -> None:
        """Redraw after a tick that changed something (the runtime's on_tick hook)."""
        if not self._enabled:
            return
        if self._mode == "branch" and self._progress is None:
            from frida_bt.live import Progress, phase_names

            self._progress = Progress(view.root, tick=view.tick)  # sees every later tick as it runs
            view.tree.add_visitor(self._progress)
            self._phases = phase_names()
        # a quiet stretch (a long move) still moves the progress line's clock, a few times a second
        if not view.changed and time.monotonic() - self._drawn < QUIET_REDRAW_S:
            return
        self._drawn = time.monotonic()
        if self._live is None:
            self._live = Live(Text(""), console=self._console, auto_refresh=False, transient=False)
            self._live.__enter__()
        self._live.update(Text(self.frame(view) + "\n"), refresh=True)

    def frame(self, view: Any) -> str:
        """The text drawn after the tick ``view`` describes."""
        if self._mode == "branch":
            from frida_bt.live import render_branch

            return render_branch(view.root, self._progress, view.tick, view.sim_time, width=self._console.width,
                                 phase_of=self._phases)
        import py_trees

        drawing = py_trees.display.unicode_tree(view.root, show_status=True)
        return f"tick {view.tick}  t={view.sim_time:.2f} s\n" + drawing.rstrip("\n")


def print_result(console: Console, result: RunResult) -> None:
    """Print the outcome, the failure, timings and outputs."""
    style = "bold green" if result.ok else "bold red"
    console.print(Text(result.status, style=style), Text(
        f"  {result.ticks} ticks, {result.sim_time_s:.2f} s sim, {result.wall_time_s:.2f} s wall, seed {result.seed}"))
    if result.failure is not None:
        f = result.failure
        console.print(Text(f"failure: {f.kind.value}/{f.code} at {f.node or '?'}: {f.message}", style="red"))
    if result.phases:
        table = Table("phase", "wall ms", box=None, pad_edge=False)
        for name, ms in sorted(result.phases.items(), key=lambda kv: -kv[1]):
            if ms >= 0.05:  # leaf types that never ran would only add noise
                table.add_row(name, f"{ms:.1f}")
        console.print(table)
    from frida_bt.trace import summarize

    for key, value in result.outputs.items():
        console.print(Text(f"output {key} = {summarize(value, 200)}"))
    if result.oracle is not None:
        console.print(Text("oracle: " + ", ".join(f"{k}={summarize(v)}" for k, v in result.oracle.items())))


# --------------------------------------------------------------------------- frida-bt list


def behaviour_catalog() -> list[dict[str, Any]]:
    """Describe every registered behaviour from its class attributes (no backend needed)."""
    import importlib

    from frida_bt.behaviours.base import BEHAVIOURS

    importlib.import_module("frida_bt.behaviours")  # registers the built-ins
    out = []
    for name, cls in BEHAVIOURS.items():
        out.append({
            "name": name,
            "doc": (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else "",
            "kind": "condition" if _is_condition(cls) else "action",
            "params": [_param(f) for f in dataclasses.fields(cls.Params)],
            "inputs": [_port(p) for p in cls.inputs],
            "outputs": [_port(p) for p in cls.outputs],
            "resources": sorted(cls.resources),
            "needs": list(cls.needs),
        })
    return out


def _is_condition(cls: type) -> bool:
    from frida_bt.behaviours.base import Condition

    return issubclass(cls, Condition)


def _param(f: dataclasses.Field) -> dict[str, Any]:
    from frida_bt.result import jsonable

    meta = f.metadata or {}
    has_default = f.default is not dataclasses.MISSING
    entry: dict[str, Any] = {
        "name": f.name,
        "type": f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type)),
        "required": not has_default and f.default_factory is dataclasses.MISSING,
        "default": jsonable(f.default) if has_default else None,
        "doc": meta.get("doc", ""),
    }
    for k in ("min", "max", "choices"):
        if meta.get(k) is not None:
            entry[k] = jsonable(meta[k])
    return entry


def _port(p: Any) -> dict[str, Any]:
    return {"name": p.name, "key": p.key.name, "type": p.key.type_name, "required": p.required,
            "doc": p.doc or p.key.doc}


def print_catalog(console: Console, catalog: list[dict[str, Any]]) -> None:
    """Print the catalogue as one block per behaviour."""
    for b in catalog:
        console.print(Text.assemble((b["name"], "bold"), f" ({b['kind']})  {b['doc']}"))
        for p in b["params"]:
            default = "required" if p["required"] else f"default {p['default']!r}"
            extra = "".join(f", {k} {p[k]}" for k in ("min", "max", "choices") if k in p)
            console.print(Text(f"    param  {p['name']}: {p['type']} ({default}{extra})  {p['doc']}"))
        for direction in ("inputs", "outputs"):
            for port in b[direction]:
                opt = "" if port["required"] else " (optional)"
                console.print(Text(f"    {direction[:-1]:<6} {port['name']} -> {port['key']}: {port['type']}{opt}"))
        if b["resources"]:
            console.print(Text(f"    uses   {', '.join(b['resources'])}"))
