"""Host-tick latency: frida's sim pick as one child of a host py_trees tree ticking at 50 Hz of wall time.

    frida-bt bench embed --json -

The host is what a task manager looks like: a selector whose first child
watches an e-stop (RUNNING, which halts everything below it, once the e-stop
is set) and whose second runs frida's ``trees/pick.yaml``.  The host loop
ticks the tree, steps the sim world one control period (physics stands still
while a compute Job is out, ``jobs.ComputeWorker``) and sleeps to the next
20 ms slot.  Planning, grasp search and perception run in the compute worker
meanwhile.

Per host tick it records the wall time of the tick and of the tick plus the
world step (what the host waits for before it can look at its e-stop again),
and how much of that the host thread spent waiting in the OS run queue (other
processes on a shared machine; ``/proc/thread-self/schedstat``), so
``own_*`` figures (wall minus run-queue wait) say what frida costs the host,
whatever the machine's load.  ``compute_ticks`` counts the host ticks that ran
while a compute Job's function was running: the host kept its rate through
them.  ``--estop-at T`` sets the e-stop at host tick T.
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from frida_bt.backends.bundle import Backends
from frida_bt.bench._latency import histogram

PICK = Path(__file__).resolve().parents[2] / "trees" / "pick.yaml"
RATE_HZ = 50.0
"""The host's tick rate, wall time."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bench's flags."""
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--object", default="bottle")
    parser.add_argument("--estop-at", type=int, default=None, help="set the e-stop at this host tick")
    parser.add_argument("--max-wall", type=float, default=300.0, help="give up after this many wall seconds")


class EStop(py_trees.behaviour.Behaviour):
    """FAILURE while the e-stop is clear (the selector goes on to the task); RUNNING once it is set (halts it)."""

    def __init__(self) -> None:
        super().__init__("estop")
        self.pressed = False

    def update(self) -> Status:
        """Hold everything below while pressed."""
        return Status.RUNNING if self.pressed else Status.FAILURE


@dataclass
class HostTick:
    """One host tick, milliseconds of wall time."""

    tick_ms: float
    """``tree.tick()``."""
    loop_ms: float
    """The tick and the world step: what the host waits for."""
    queued_ms: float
    """Of ``loop_ms``, the host thread's wait in the OS run queue (other processes)."""
    computing: bool
    """A compute Job's function was running when the tick started."""


@dataclass
class HostRun:
    """A host-driven pick: every host tick, the outcome and where the e-stop halted it."""

    ticks: list[HostTick] = field(default_factory=list)
    status: str = "RUNNING"
    pick: Any = None
    backends: Backends = field(default_factory=Backends)
    estop_tick: int | None = None
    halted_tick: int | None = None
    """The first host tick after the e-stop at whose end the pick was no longer running."""


def _queued_ns() -> int:
    """This thread's total run-queue wait so far, ns (0 where the kernel does not say)."""
    try:
        with open("/proc/thread-self/schedstat") as f:
            return int(f.read().split()[1])
    except (OSError, IndexError, ValueError):
        return 0


def host_pick(seed: int = 1, obj: str = "bottle", estop_at: int | None = None, max_wall: float = 300.0,
              rate_hz: float = RATE_HZ, estop_in_compute: int | None = None) -> HostRun:
    """Run the sim pick under a host tree at ``rate_hz`` of wall time; the world is left open.

    ``estop_at`` sets the e-stop at that host tick; ``estop_in_compute`` at the n-th host tick
    (from 1) that starts while a compute Job's function runs (a plan or a grasp search mid-way).
    """
    from frida_bt import load_tree
    from frida_bt.backends import make_backends
    from frida_bt.backends.jobs import COMPUTE

    pick = load_tree(PICK, object=obj)
    estop = EStop()
    task = py_trees.composites.Sequence("task", memory=True, children=[py_trees.behaviours.Success("announce"), pick])
    host = py_trees.composites.Selector("host", memory=False, children=[estop, task])
    tree = py_trees.trees.BehaviourTree(host)
    backends = make_backends("sim", seed=seed)
    world, period = backends.world, 1.0 / rate_hz
    assert world is not None, "the sim bundle has a world"
    out = HostRun(pick=pick, backends=backends, estop_tick=estop_at)
    try:
        tree.setup(**backends)
        wall0 = next_slot = time.perf_counter()
        while time.perf_counter() - wall0 < max_wall:
            n = len(out.ticks)
            computing = COMPUTE.busy()
            in_compute = sum(t.computing for t in out.ticks) + computing
            if (estop_at is not None and n == estop_at) or (computing and in_compute == estop_in_compute):
                estop.pressed, out.estop_tick = True, n
            q0, t0 = _queued_ns(), time.perf_counter()
            tree.tick()
            t1 = time.perf_counter()
            world.step(world.control_period)
            t2, q1 = time.perf_counter(), _queued_ns()
            out.ticks.append(HostTick((t1 - t0) * 1e3, (t2 - t0) * 1e3, (q1 - q0) / 1e6, computing))
            if estop.pressed and out.halted_tick is None and pick.status is not Status.RUNNING:
                out.halted_tick = n  # the pick's leaves cancelled their Jobs, which stops the arm
                break
            if host.status in (Status.SUCCESS, Status.FAILURE):
                break
            next_slot += period
            time.sleep(max(0.0, next_slot - time.perf_counter()))
            next_slot = max(next_slot, time.perf_counter() - period)  # after a long tick, do not catch up in a burst
        out.status = host.status.value
    finally:
        COMPUTE.wait()
        tree.shutdown()
    return out


def _summary(values: list[float], prefix: str) -> dict[str, float]:
    ordered = sorted(values)
    q = statistics.quantiles(ordered, n=100) if len(ordered) > 1 else ordered * 99
    return {f"{prefix}_p50_ms": round(statistics.median(ordered), 3), f"{prefix}_p95_ms": round(q[94], 3),
            f"{prefix}_max_ms": round(ordered[-1], 3)}


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run one host-driven pick; return the host-tick latency figures."""
    result = host_pick(args.seed, args.object, args.estop_at, args.max_wall)
    world = result.backends.world
    assert world is not None, "the sim bundle has a world"
    oracle = dict(world.oracle())
    result.backends.close()
    ticks = result.ticks
    loop = [t.loop_ms for t in ticks]
    own = [t.loop_ms - t.queued_ms for t in ticks]
    return {"bench": "embed", "tree": "pick.yaml", "object": args.object, "seed": args.seed, "rate_hz": RATE_HZ,
            "status": result.status, "lifted": bool(oracle.get("lifted")), "host_ticks": len(ticks),
            "compute_ticks": sum(t.computing for t in ticks),
            "compute_own_max_ms": round(max((t.loop_ms - t.queued_ms for t in ticks if t.computing), default=0.0), 3),
            **_summary(loop, "tick"), **_summary([t.tick_ms for t in ticks], "tree_tick"), **_summary(own, "own"),
            "estop_tick": result.estop_tick, "halted_tick": result.halted_tick,
            "latency": {"host tick + world step": histogram(loop), "of which the host's own": histogram(own)}}
