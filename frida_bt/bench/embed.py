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

``longest`` describes the longest host ticks (``longest_own``: by their own
time, the run-queue wait left out), so a slow one says what it was doing: the
leaf whose tick took longest, the physics steps the world advanced, the
compute Jobs started and the one running in the worker (and the worker's
CPU time meanwhile), the host thread's CPU, run-queue and blocked time (blocked
in ``tree.tick()``, ``tick_blocked_ms``, is waiting for the GIL: no leaf waits),
whether the step found physics held, and garbage collection (a ``gc`` callback;
it holds the GIL in whichever thread runs it).  ``physics_steps_max``,
``tick_blocked_max_ms``, ``gc_max_ms`` and ``gc_oldest_generation`` sum those
up over the run; ``renders_in_child`` counts the camera frames the compute
child drew (``backends.sim.render_process``) and ``searches_in_child`` the grasp
searches it ran (``backends.child_process``); ``load_avg_1m`` is the
machine's load average before and after the run.
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import threading
import time
from collections.abc import Callable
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
LONGEST = 8
"""How many of the longest host ticks the JSON line describes."""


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
    """One host tick, milliseconds of wall time, and what it did."""

    tick_ms: float
    """``tree.tick()``."""
    loop_ms: float
    """The tick and the world step: what the host waits for."""
    queued_ms: float
    """Of ``loop_ms``, the host thread's wait in the OS run queue (other processes)."""
    computing: bool
    """A compute Job's function was running when the tick started."""
    cpu_ms: float = 0.0
    """Of ``loop_ms``, the host thread's time on a CPU."""
    leaf: str = ""
    """The leaf whose tick took longest in this host tick."""
    leaf_ms: float = 0.0
    physics_steps: int = 0
    """240 Hz physics steps the world advanced in this host tick."""
    started: tuple[str, ...] = ()
    """The compute Jobs this tick started."""
    running: str = ""
    """The compute Job whose function ran in the worker during the tick ('' when none)."""
    worker_cpu_ms: float = 0.0
    """The compute worker's time on a CPU during the tick: what the host may have waited for the GIL behind."""
    gc_ms: float = 0.0
    """Garbage collection in the process during the tick (any thread; it holds the GIL)."""
    gc_generation: int = -1
    """The oldest generation collected during the tick (-1: none)."""
    tick_blocked_ms: float = 0.0
    """Of ``tick_ms``, neither on a CPU nor queued: no leaf waits, so this is waiting for the GIL."""
    held: bool = False
    """The world step found physics held by compute and waited (up to one control period) for the worker."""

    @property
    def blocked_ms(self) -> float:
        """Of ``loop_ms``, neither on a CPU nor queued: waiting for the GIL or for the worker."""
        return max(0.0, self.loop_ms - self.cpu_ms - self.queued_ms)

    def report(self, index: int) -> dict[str, Any]:
        """The tick as a JSON object (the bench's ``longest``)."""
        return {"tick": index, "loop_ms": round(self.loop_ms, 2), "tree_tick_ms": round(self.tick_ms, 2),
                "cpu_ms": round(self.cpu_ms, 2), "queued_ms": round(self.queued_ms, 2),
                "blocked_ms": round(self.blocked_ms, 2), "leaf": self.leaf, "leaf_ms": round(self.leaf_ms, 2),
                "physics_steps": self.physics_steps, "started": list(self.started), "running": self.running,
                "worker_cpu_ms": round(self.worker_cpu_ms, 2), "gc_ms": round(self.gc_ms, 2),
                "gc_generation": self.gc_generation, "tick_blocked_ms": round(self.tick_blocked_ms, 2),
                "held": self.held}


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


def _schedstat(task: str = "thread-self") -> tuple[int, int]:
    """A thread's total time on a CPU and in the run queue so far, ns ((0, 0) where the kernel does not say)."""
    try:
        with open(f"/proc/{task}/schedstat") as f:
            on_cpu, queued = f.read().split()[:2]
        return int(on_cpu), int(queued)
    except (OSError, ValueError):
        return 0, 0


class _LeafTimes(py_trees.visitors.VisitorBase):
    """The leaf whose tick took longest in one tree tick (the time since the node visited before it)."""

    def __init__(self) -> None:
        super().__init__(full=False)
        self.last, self.leaf, self.ms = 0.0, "", 0.0

    def initialise(self) -> None:
        self.last, self.leaf, self.ms = time.perf_counter(), "", 0.0

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        now = time.perf_counter()
        if not behaviour.children and now - self.last > self.ms:
            self.leaf, self.ms = behaviour.name, now - self.last
        self.last = now


class _GcTimes:
    """Garbage collection time and the oldest generation collected, since the last ``take``."""

    def __init__(self) -> None:
        self._t0, self.ms, self.generation = 0.0, 0.0, -1

    def __call__(self, phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            self._t0 = time.perf_counter()
        else:
            self.ms += (time.perf_counter() - self._t0) * 1e3
            self.generation = max(self.generation, info["generation"])

    def take(self) -> tuple[float, int]:
        out = (self.ms, self.generation)
        self.ms, self.generation = 0.0, -1
        return out


def _worker_task() -> str | None:
    """The compute worker thread's /proc task path, once it has started."""
    for t in threading.enumerate():
        if t.name.startswith("frida-compute") and t.native_id is not None:
            return f"self/task/{t.native_id}"
    return None


class _Probe:
    """Measures one host tick: wall, CPU and run-queue time, the world's steps, the worker, GC."""

    def __init__(self, tree: py_trees.trees.BehaviourTree, world: Any) -> None:
        from frida_bt.backends.jobs import COMPUTE

        self.compute, self.world = COMPUTE, world
        self.leaves, self.gc = _LeafTimes(), _GcTimes()
        tree.add_visitor(self.leaves)

    def __enter__(self) -> _Probe:
        gc.callbacks.append(self.gc)
        return self

    def __exit__(self, *exc: object) -> None:
        gc.callbacks.remove(self.gc)

    def start(self, computing: bool) -> None:
        """Before the tree's tick; ``computing``: a compute Job's function was running as it began."""
        self.task = _worker_task()
        self.worker0 = _schedstat(self.task)[0] if self.task else 0
        self.started0, self.steps0 = self.compute.started, self.world.physics_steps
        self.computing = computing
        self.gc.take()
        self.host0, self.wall0 = _schedstat(), time.perf_counter()

    def tree_ticked(self) -> None:
        self.wall1, self.host1 = time.perf_counter(), _schedstat()
        self.held = self.compute.holding()

    def finish(self) -> HostTick:
        wall2, host1 = time.perf_counter(), _schedstat()
        task = self.task or _worker_task()
        worker_ms = (_schedstat(task)[0] - self.worker0) / 1e6 if task else 0.0
        names = self.compute.names
        started = tuple(names[self.started0:self.compute.started])
        running = names[self.started0 - 1] if self.computing and self.started0 else (started[-1] if started else "")
        gc_ms, generation = self.gc.take()
        tick_ms = (self.wall1 - self.wall0) * 1e3
        tick_blocked = tick_ms - sum(b - a for a, b in zip(self.host0, self.host1, strict=True)) / 1e6
        return HostTick(tick_ms, (wall2 - self.wall0) * 1e3, (host1[1] - self.host0[1]) / 1e6,
                        self.computing, cpu_ms=(host1[0] - self.host0[0]) / 1e6, leaf=self.leaves.leaf,
                        leaf_ms=self.leaves.ms * 1e3, physics_steps=self.world.physics_steps - self.steps0,
                        started=started, running=running, worker_cpu_ms=worker_ms, gc_ms=gc_ms,
                        gc_generation=generation, tick_blocked_ms=max(0.0, tick_blocked), held=self.held)


def host_pick(seed: int = 1, obj: str = "bottle", estop_at: int | None = None, max_wall: float = 300.0,
              rate_hz: float = RATE_HZ, estop_in_compute: int | None = None, *, tree_path: Path = PICK,
              scene: str | None = None, **params: Any) -> HostRun:
    """Run the sim pick (or the tree at ``tree_path`` with ``params``) under a host tree at ``rate_hz`` of
    wall time, in ``scene`` (default: the seed's); the world is left open.

    ``estop_at`` sets the e-stop at that host tick; ``estop_in_compute`` at the n-th host tick
    (from 1) that starts while a compute Job's function runs (a plan or a grasp search mid-way).
    """
    from frida_bt import load_tree
    from frida_bt.backends import make_backends
    from frida_bt.backends.jobs import COMPUTE

    pick = load_tree(tree_path, object=obj, **params)
    estop = EStop()
    task = py_trees.composites.Sequence("task", memory=True, children=[py_trees.behaviours.Success("announce"), pick])
    host = py_trees.composites.Selector("host", memory=False, children=[estop, task])
    tree = py_trees.trees.BehaviourTree(host)
    backends = make_backends("sim", seed=seed, scene=scene)
    world, period = backends.world, 1.0 / rate_hz
    assert world is not None, "the sim bundle has a world"
    out = HostRun(pick=pick, backends=backends, estop_tick=estop_at)
    try:
        tree.setup(**backends)
        with _Probe(tree, world) as probe:
            wall0 = next_slot = time.perf_counter()
            in_compute = 0  # host ticks so far that began while a compute Job's function ran
            while time.perf_counter() - wall0 < max_wall:
                n = len(out.ticks)
                computing = COMPUTE.busy()
                in_compute += computing
                if (estop_at is not None and n == estop_at) or (computing and in_compute == estop_in_compute):
                    estop.pressed, out.estop_tick = True, n
                probe.start(computing)
                tree.tick()
                probe.tree_ticked()
                world.step(world.control_period)
                out.ticks.append(probe.finish())
                if estop.pressed and out.halted_tick is None and pick.status is not Status.RUNNING:
                    out.halted_tick = n  # the pick's leaves cancelled their Jobs, which stops the arm
                    break
                if host.status in (Status.SUCCESS, Status.FAILURE):
                    break
                next_slot += period
                time.sleep(max(0.0, next_slot - time.perf_counter()))
                next_slot = max(next_slot, time.perf_counter() - period)  # after a long tick, do not catch up
        out.status = host.status.value
    finally:
        COMPUTE.wait()
        tree.shutdown()
    return out


def _longest(ticks: list[HostTick], key: Callable[[HostTick], float]) -> list[dict[str, Any]]:
    """The :data:`LONGEST` ticks by ``key``, longest first, as JSON objects."""
    return [t.report(i) for i, t in sorted(enumerate(ticks), key=lambda it: -key(it[1]))[:LONGEST]]


def _summary(values: list[float], prefix: str) -> dict[str, float]:
    ordered = sorted(values)
    q = statistics.quantiles(ordered, n=100) if len(ordered) > 1 else ordered * 99
    return {f"{prefix}_p50_ms": round(statistics.median(ordered), 3), f"{prefix}_p95_ms": round(q[94], 3),
            f"{prefix}_max_ms": round(ordered[-1], 3)}


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run one host-driven pick; return the host-tick latency figures."""
    from frida_bt.backends.child_process import CHILD
    from frida_bt.backends.grasping.gpd import SEARCH_TARGET
    from frida_bt.backends.sim.render_process import RENDERER

    load_before, renders, searches = os.getloadavg()[0], RENDERER.renders, CHILD.calls[SEARCH_TARGET]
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
            "physics_steps_max": max((t.physics_steps for t in ticks), default=0),
            "tick_blocked_max_ms": round(max((t.tick_blocked_ms for t in ticks), default=0.0), 3),
            "gc_max_ms": round(max((t.gc_ms for t in ticks), default=0.0), 3),
            "gc_oldest_generation": max((t.gc_generation for t in ticks), default=-1),
            "renders_in_child": RENDERER.renders - renders,
            "searches_in_child": CHILD.calls[SEARCH_TARGET] - searches,
            "load_avg_1m": [round(load_before, 2), round(os.getloadavg()[0], 2)],
            "longest": _longest(ticks, lambda t: t.loop_ms),
            "longest_own": _longest(ticks, lambda t: t.loop_ms - t.queued_ms),
            "latency": {"host tick + world step": histogram(loop), "of which the host's own": histogram(own)}}
