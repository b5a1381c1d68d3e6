"""Cancel during motion: how fast a canceled run stops the arm, on the sim.

``frida-bt bench cancel --runs N [--seed S] [--tree trees/pick.yaml] [k=v ...] --json PATH|-``

Run ``i`` builds the sim with scene seed ``S + i`` and draws its cancel moment
from a generator seeded with ``(S, i)``: a sim time in ``[0.2, --latest]``
seconds.  The cancel fires at the first tick at or after that moment at which
the arm moves (a joint faster than ``MOVING_RAD_S``), so every fired cancel
lands during motion; a run that ends before is counted in ``ended_first``.
After the run returns (``after_cancel='hold'``) the world is stepped one
physics step (1/240 s) at a time.  The arm's stop time is the sim time until
it stops moving on past where it was when the cancel fired (the peak of its
distance from there, ``overshoot_mrad``, largest joint); the position hold then
pulls it back and it settles (``settle_ms``: no joint faster than
``STILL_RAD_S``).  ``within_one_tick`` counts the runs that stopped within the
physics of one tick (5 steps, 20.8 ms); the hold drift is how far the arm creeps in the 0.5 s
after it settled.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from frida_bt.bench import add_tree_arguments, tree_params

MOVING_RAD_S = 0.05
"""A joint faster than this: the arm is moving (a cancel at this tick lands during motion)."""
STILL_RAD_S = 0.01
"""Every joint slower than this: the arm has stopped."""
STOP_CAP_S = 0.5
"""Stop watching the arm after this much sim time (an arm still moving on then has not stopped)."""
TICK_S = 5 / 240
"""One tick on the sim: its control period (``CONTROL_PERIOD`` in backends/sim/world.py), 5 physics
steps of 1/240 s, 20.8 ms."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``frida-bt bench cancel``."""
    parser.add_argument("--runs", type=int, default=100, help="canceled runs")
    parser.add_argument("--seed", type=int, default=0, help="first scene seed; also seeds the cancel moments")
    parser.add_argument("--latest", type=float, default=12.0, help="latest cancel moment, sim seconds")
    add_tree_arguments(parser)


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the cancels; return the JSON line."""
    from frida_bt.errors import UsageError

    if args.runs < 1:
        raise UsageError("--runs: at least 1 run")
    params = tree_params(args)
    stops = [one(args.tree, params, args.seed + i, np.random.default_rng([args.seed, i]), args.latest)
             for i in range(args.runs)]
    fired = [s for s in stops if s is not None]
    stop_ms = [s["stop_ms"] for s in fired]
    return {"bench": "cancel", "tree": str(args.tree), "runs": args.runs, "seed": args.seed,
            "canceled_in_motion": len(fired), "ended_first": args.runs - len(fired),
            "within_one_tick": sum(s["stop_ms"] <= TICK_S * 1000 + 1e-6 for s in fired),
            "stop_ms": _spread(stop_ms), "overshoot_mrad": _spread([s["overshoot_mrad"] for s in fired]),
            "settle_ms": _spread([s["settle_ms"] for s in fired]),
            "speed_at_cancel_rad_s": _spread([s["speed"] for s in fired]),
            "hold_drift_rad_max": round(max((s["drift"] for s in fired), default=0.0), 5),
            "all_canceled": all(s["status"] == "CANCELED" for s in fired)}


def one(tree: Path, params: dict[str, Any], seed: int, rng: np.random.Generator, latest: float) -> dict[str, Any] | None:
    """One run canceled at a random moment of motion; None when the run ended before it."""
    from frida_bt import run as run_tree
    from frida_bt.backends import make_backends

    at = float(rng.uniform(0.2, latest))
    kw = make_backends("sim", seed=seed)
    world = kw["world"]
    seen: dict[str, float] = {}
    stopped_at: list[np.ndarray] = []

    def cancel() -> bool:
        if "t" not in seen and world.now >= at and _speed(world) > MOVING_RAD_S:
            seen.update(t=float(world.now), speed=_speed(world))
            stopped_at.append(np.array(world.arm.joints()))
        return "t" in seen

    try:
        result = run_tree(tree, params, backends=kw, cancel=cancel)
        if "t" not in seen:
            return None
        stop = _after_stop(world, stopped_at[0])
        still = np.array(world.arm.joints())
        world.step(0.5)
        drift = float(np.abs(np.array(world.arm.joints()) - still).max())
    finally:
        world.close()
    return {"status": result.status, "speed": seen["speed"], **stop, "drift": drift}


def _speed(world: Any) -> float:
    return float(np.abs(world.arm.velocities()).max())


def _after_stop(world: Any, at_cancel: np.ndarray) -> dict[str, float]:
    """Step the world after the stop: when the arm stopped moving on, how far, and when it settled (ms, mrad)."""
    peak = peak_t = t = 0.0
    settle = float("inf")
    while t < STOP_CAP_S:
        t += world.step(1 / 240)
        moved = float(np.abs(np.array(world.arm.joints()) - at_cancel).max())
        if moved > peak:
            peak, peak_t = moved, t
        if _speed(world) < STILL_RAD_S:
            settle = t
            break
    stop = peak_t if t < STOP_CAP_S or peak_t < t else float("inf")
    return {"stop_ms": stop * 1000, "overshoot_mrad": peak * 1000, "settle_ms": settle * 1000}


def _spread(values: list[float]) -> dict[str, float]:
    if not values:
        return {}
    finite = [v for v in values if np.isfinite(v)]
    return {"p50": round(float(np.median(values)), 2), "p95": round(float(np.percentile(values, 95)), 2),
            "max": round(max(values), 2), "min": round(min(finite), 2) if finite else float("inf")}
