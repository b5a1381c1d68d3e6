"""Run a tree: the tree as a function, and the tree as a subtree of a host.

:func:`load_tree` gives a py_trees subtree that a host tree ticks without
blocking.  :func:`run` owns the whole loop: build the backends, set the tree
up, then {tick; stop on SUCCESS/FAILURE; advance the world one control period
(or just the clock); check for cancellation}, leave the robot safe (stop the
tree so running Jobs are cancelled, ``motion.stop()``) and return a
:class:`RunResult`.

Time is the run's clock.  With a world (the sim) or a :class:`SimClock`, the
clock is sim time and moves only between ticks, so runs are deterministic and
faster than real time; ``realtime=True`` paces them to the wall clock.  With
any other clock (a robot) the loop sleeps one period between ticks.

**Phases** (``RunResult.phases``): wall milliseconds per behaviour type, summed
over every leaf of that type (``detect``, ``cluster_object``,
``generate_grasps``, ``move_to_grasp``, ...), so the keys are the same for
every tree and every run; ``tree`` is the time in composites and decorators
(frida's and py_trees' own overhead).  A node's time is the time from the
previous node's tick to its own, as a visitor sees them, so a leaf's first poll
(where sim compute jobs run) counts in its type.  With a world, ``world.step``
holds the physics time between ticks.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from frida_bt.clock import Clock, SimClock
from frida_bt.errors import UsageError
from frida_bt.result import RunResult
from frida_bt.types import Failure, FailureKind

__all__ = ["RunResult", "TickView", "load_tree", "run"]

CONTROL_PERIOD = 0.02
"""Seconds of sim time per tick when the world does not say (50 Hz, the arm's control rate)."""

TREE_PHASE = "tree"
"""The phase of composites, decorators and the TreeRoot: the tree's own overhead."""

MAX_SIM_TIME = 600.0
"""Default limit on a run's clock time, seconds; the run fails with TIMEOUT past it."""

Cancel = threading.Event | Callable[[], bool] | None


def load_tree(path: str | Path, /, *, search_path: Sequence[str | Path] = (), namespace: str | None = None,
              **params: Any) -> Any:
    """Load a tree file into a py_trees subtree (a ``TreeRoot``) with typed ``params``.

    Args:
        path: the tree file.
        search_path: extra directories for ``include``; the file's own directory always comes first.
        namespace: the blackboard namespace of its keys; default a fresh ``/frida/<stem>_<n>``.
        **params: the tree's params by name, typed (``attempts=3``).

    Returns:
        The TreeRoot: a py_trees behaviour to add under a host tree, set up with the backends.

    Raises:
        TreeConfigError: every problem of the file and the params, with file:line:col.
    """
    from frida_bt import trees

    return trees.load_tree(Path(path), params, search_path=[Path(p) for p in search_path], namespace=namespace)


class TickView:
    """What the per-tick callback of :func:`run` sees."""

    def __init__(self, tree: py_trees.trees.BehaviourTree, root: Any) -> None:
        self.tree = tree
        self.root = root
        self.tick = 0
        self.sim_time = 0.0
        self.changed = True


class _Phases(py_trees.visitors.VisitorBase):
    """Attribute each tick's wall time to the behaviour type of the node that just ticked."""

    def __init__(self, root: py_trees.behaviour.Behaviour) -> None:
        super().__init__(full=False)
        names = _behaviour_names()
        self.phase_of = {id(n): (names.get(type(n), type(n).__name__) if not n.children else TREE_PHASE)
                         for n in root.iterate()}
        self.ms: dict[str, float] = dict.fromkeys(sorted(set(self.phase_of.values())), 0.0)
        self.last = 0.0
        self.changed = False
        self._status: dict[int, Status] = {}

    def initialise(self) -> None:
        self.last = time.perf_counter()
        self.changed = False

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        now = time.perf_counter()
        phase = self.phase_of.get(id(behaviour))
        if phase is not None:
            self.ms[phase] += (now - self.last) * 1e3
        self.last = now
        if self._status.get(id(behaviour)) is not behaviour.status:
            self._status[id(behaviour)] = behaviour.status
            self.changed = True


def _behaviour_names() -> dict[type, str]:
    """Leaf class -> the short name trees use for it."""
    from frida_bt.behaviours.base import BEHAVIOURS

    return {cls: name for name, cls in BEHAVIOURS.items()}


def run(tree: str | Path | Any, params: Mapping[str, Any] | None = None, *,
        backends: str | Mapping[str, Any] = "sim", clock: Clock | None = None, seed: int = 0,
        cancel: Cancel = None, inputs: Mapping[str, Any] | None = None, max_sim_time: float = MAX_SIM_TIME,
        trace: Any = None, record: Any = None, realtime: bool = False, scene: str | None = None,
        gui: bool = False, inject: str | None = None, search_path: Sequence[str | Path] = (),
        on_tick: Callable[[TickView], None] | None = None) -> RunResult:
    """Run a tree to completion and return its result.

    Args:
        tree: a tree file, or a TreeRoot from :func:`load_tree` (then ``params`` must be empty).
        params: the tree's params, typed.
        backends: a bundle name ('sim', 'fake', ...) or ready setup kwargs (kept open: the caller owns them).
        clock: the run's clock; default the bundle's, else a fresh SimClock.
        seed: seeds the backends' rng and the scene.
        cancel: a threading.Event or a callable; when set or true the run stops with CANCELED.
        inputs: blackboard values the tree declares as ``inputs``.
        max_sim_time: limit on clock time, seconds; past it the run fails with TIMEOUT.
        trace: a JSONL path or a :class:`frida_bt.trace.Trace` to record every tick into.
        record: an ``.rrd`` path or a Recorder; the tree's status is logged over sim time.
        realtime: pace sim time to the wall clock (for watching with ``gui``).
        scene: the sim scene name or file.
        gui: open the physics window (sim).
        inject: a failure-injection script (fake).
        search_path: extra include directories.
        on_tick: called after every tick with a :class:`TickView`.

    Returns:
        The :class:`RunResult`.

    Raises:
        TreeConfigError: the tree or its params are wrong.
        UsageError: an unknown backend or scene, a backend missing for a leaf, bad flags.
    """
    from frida_bt.backends import complete, make_backends
    from frida_bt.recording import NullRecorder
    from frida_bt.trace import Trace

    root = tree if not isinstance(tree, (str, Path)) else load_tree(tree, search_path=search_path, **dict(params or {}))
    if root is tree and params:
        raise UsageError("params go to load_tree() when run() is given a loaded tree")
    owned = isinstance(backends, str)
    kwargs = (make_backends(backends, seed=seed, scene=scene, gui=gui, inject=inject) if owned
              else complete(dict(backends), seed=seed))
    recorder = _use_recorder(kwargs, record)
    if clock is not None:
        kwargs["clock"] = clock
    tracer = Trace(trace) if isinstance(trace, (str, Path)) else trace
    if tracer is None and record is not None:
        tracer = Trace(None, timings=False)  # the recording's tree status comes from the trace's visitor
    if record is not None:
        from frida_bt.scene_recording import observe_scene

        observe_scene(tracer, recorder, kwargs)  # the scene: the backends' values and the world, per tick
    try:
        result = _run_loop(root, kwargs, tracer, cancel=cancel, inputs=inputs, max_sim_time=max_sim_time,
                           realtime=realtime, seed=seed, on_tick=on_tick,
                           header=_header(tree, root, backends if owned else "custom", params, scene=scene,
                                          inject=inject, max_sim_time=max_sim_time, search_path=search_path,
                                          inputs=inputs, realtime=realtime, gui=gui) if tracer is not None else {})
    finally:
        if tracer is not None and tracer is not trace:
            tracer.close()
        if record is not None and not isinstance(recorder, NullRecorder):
            recorder.close()
        if owned and kwargs.get("world") is not None:
            kwargs["world"].close()
    return result


def _run_loop(root: Any, kwargs: dict[str, Any], tracer: Any, *, cancel: Cancel, inputs: Mapping[str, Any] | None,
              max_sim_time: float, realtime: bool, seed: int, on_tick: Callable[[TickView], None] | None,
              header: dict[str, Any]) -> RunResult:
    loop = _Loop(root, tracer.wrap_backends(kwargs) if tracer is not None else kwargs, tracer)
    loop.start(inputs, header={"tree": root.name, "seed": seed, **header})
    try:
        failure = loop.spin(cancel, max_sim_time, realtime, on_tick)
    finally:
        _make_safe(loop.bt, root, loop.kwargs)
    return loop.result(failure, seed)


class _Loop:
    """One run's tick loop: the tree, its backends, clock, trace and timings."""

    def __init__(self, root: Any, kwargs: dict[str, Any], tracer: Any) -> None:
        self.root, self.kwargs, self.tracer = root, kwargs, tracer
        self.clock, self.world, self.recorder = kwargs["clock"], kwargs.get("world"), kwargs["recorder"]
        self.period = float(getattr(self.world, "control_period", CONTROL_PERIOD))
        self.bt = py_trees.trees.BehaviourTree(root)
        self.phases = _Phases(root)
        self.bt.add_visitor(self.phases)
        self.view = TickView(self.bt, root)
        self.wall0 = self.t0 = self.world_ms = 0.0

    def start(self, inputs: Mapping[str, Any] | None, header: dict[str, Any]) -> None:
        """Set the tree up with the backends, write the inputs, start the clocks."""
        if self.tracer is not None:
            self.tracer.attach(self.bt, self.root, getattr(self.root, "namespace", "/"))
        self.bt.setup(**self.kwargs)
        if inputs:
            self.root.set_inputs(dict(inputs))
        if self.tracer is not None:
            self.tracer.begin(**header)
        self.wall0, self.t0 = time.perf_counter(), self.clock.now()

    def spin(self, cancel: Cancel, max_sim_time: float, realtime: bool,
             on_tick: Callable[[TickView], None] | None) -> Failure | None:
        """Tick until the tree ends; return the runtime's own failure (canceled, timed out) or None."""
        name = self.root.name
        while True:
            if _canceled(cancel):
                return Failure(FailureKind.CANCELED, "CANCELED", "the run was canceled", name)
            now = self.clock.now() - self.t0
            self._tick(now)
            if on_tick is not None:
                on_tick(self.view)
            if self.root.status in (Status.SUCCESS, Status.FAILURE):
                return None
            if now + self.period > max_sim_time + 1e-9:  # the next tick would start past the limit
                return Failure(FailureKind.TIMEOUT, "TIMEOUT", f"no result within {max_sim_time:g} s", name)
            self.world_ms += _advance(self.clock, self.world, self.period, realtime, self.wall0, self.t0)

    def _tick(self, now: float) -> None:
        self.recorder.set_time(now)
        self.bt.tick()
        self.view.tick, self.view.sim_time, self.view.changed = self.view.tick + 1, now, self.phases.changed
        if self.tracer is not None:
            rec = self.tracer.tick(self.view.tick, now)
            for path, status in rec.get("status", {}).items():
                self.recorder.log_status(path, status)

    def result(self, failure: Failure | None, seed: int) -> RunResult:
        """Build the RunResult; write the trace's end record and the recording's last line."""
        root = self.root
        status = root.status if failure is None else Status.FAILURE
        if status is Status.FAILURE and failure is None:
            failure = root.last_failure() or Failure(FailureKind.EXECUTION, "UNKNOWN",
                                                     "the tree failed without a reason", root.name)
        ms = dict(self.phases.ms)
        if self.world is not None:
            ms["world.step"] = self.world_ms
        result = RunResult(
            status="SUCCESS" if status is Status.SUCCESS else "FAILURE", failure=failure,
            outputs=dict(root.outputs()), ticks=self.view.tick, sim_time_s=self.clock.now() - self.t0,
            wall_time_s=time.perf_counter() - self.wall0, phases=ms, seed=seed, oracle=_oracle(self.world),
        )
        if self.tracer is not None:
            self.tracer.end(**result.to_json(timings=self.tracer.timings))
        self.recorder.set_time(result.sim_time_s)
        self.recorder.log_text("run", result.status + (f" {failure.code} at {failure.node}: {failure.message}"
                                                       if failure else ""))
        return result


def _advance(clock: Clock, world: Any, period: float, realtime: bool, wall0: float, t0: float) -> float:
    """Move time on by one period; return the wall ms spent stepping the world."""
    ms = 0.0
    if world is not None:
        before, w0 = clock.now(), time.perf_counter()
        dt = world.step(period)
        ms = (time.perf_counter() - w0) * 1e3
        # The sim bundle may share its clock with the world; advance it only if the world did not.
        if isinstance(clock, SimClock) and clock.now() == before:
            clock.advance(dt)
    elif isinstance(clock, SimClock):
        clock.advance(period)
    else:
        time.sleep(period)  # a wall clock: a robot; tick at the control rate
        return ms
    if realtime:
        ahead = (clock.now() - t0) - (time.perf_counter() - wall0)
        if ahead > 0:
            time.sleep(ahead)
    return ms


def _make_safe(bt: py_trees.trees.BehaviourTree, root: Any, kwargs: Mapping[str, Any]) -> None:
    """Stop the tree (cancelling running Jobs) and the arm."""
    if root.status is Status.RUNNING:
        root.stop(Status.INVALID)
    motion = kwargs.get("motion")
    if motion is not None:
        motion.stop()
    bt.shutdown()


def _use_recorder(kwargs: dict[str, Any], record: Any) -> Any:
    """Install the run's recorder (an .rrd path or a Recorder) in the setup kwargs and the backends."""
    from frida_bt.recording import RerunRecorder

    if record is None:
        return kwargs["recorder"]
    recorder = RerunRecorder(record) if isinstance(record, (str, Path)) else record
    kwargs["recorder"] = recorder  # leaves get it as a setup kwarg; what backends compute is logged by
    return recorder                # frida_bt.scene_recording from the tick thread, not from their workers


def _canceled(cancel: Cancel) -> bool:
    if cancel is None:
        return False
    if isinstance(cancel, threading.Event):
        return cancel.is_set()
    return bool(cancel())


def _oracle(world: Any) -> dict[str, Any] | None:
    if world is None or not hasattr(world, "oracle"):
        return None
    return dict(world.oracle())


def _header(tree: Any, root: Any, backend: str, params: Mapping[str, Any] | None, **options: Any) -> dict[str, Any]:
    """The trace's start record fields: what ran and the options a replay needs (frida_bt.trace.run_options)."""
    from frida_bt.trace import run_options

    return run_options(tree, root, backend=backend, params=_params_json(params), **options)


def _params_json(params: Mapping[str, Any] | None) -> dict[str, Any]:
    from frida_bt.result import jsonable

    return {k: jsonable(v) for k, v in (params or {}).items()}
