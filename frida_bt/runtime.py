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
previous node's tick to its own, as a visitor sees them, plus the wall time of
the compute Jobs a leaf started (they run in the compute worker, between ticks).
With a world, ``world.step`` holds the physics time between ticks.
"""

from __future__ import annotations

import os
import threading
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from frida_bt.backends.bundle import Backends
from frida_bt.clock import Clock, SimClock
from frida_bt.errors import BackendError, UsageError
from frida_bt.failures import FailureChain
from frida_bt.recording import Recorder
from frida_bt.result import CANCELED, RunResult
from frida_bt.run_options import HOLD, MAX_SIM_TIME, SAFE_POSE, Cancel, RunOptions
from frida_bt.types import Code, Failure, FailureKind

__all__ = ["HOLD", "MAX_SIM_TIME", "SAFE_POSE", "RunOptions", "RunResult", "TickView", "load_tree", "run"]

CONTROL_PERIOD = 0.02
"""Seconds of sim time per tick when the world does not say (50 Hz, the arm's control rate)."""

TREE_PHASE = "tree"
"""The phase of composites, decorators and the TreeRoot: the tree's own overhead."""

RAISE_BUGS_ENV = "FRIDA_BT_RAISE_BUGS"
"""Set to 1 (the test suite does) and a bug in our own code raises out of :func:`run`, after the
safe stop, instead of ending the run as ``INTERNAL_ERROR``."""

SAFE_STOP_S = 60.0
"""Clock seconds the tree's own failure handling (its safe pose) gets after the run's time limit: the
leaves running at the limit fail with TIMEOUT and the tree goes on; a move to nav_pose takes under 10 s."""

AT_POSE_RAD = 0.02
"""An arm within this of a named pose in every joint is at that pose (the sim tracks to ~1 mrad)."""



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
        from frida_bt.backends.jobs import COMPUTE

        self._compute = COMPUTE
        self._next_compute = COMPUTE.started
        self.compute_phase: dict[int, str] = {}
        """Compute worker index -> the phase of the leaf whose poll started it."""

    def initialise(self) -> None:
        self.last = time.perf_counter()
        self.changed = False

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        now = time.perf_counter()
        phase = self.phase_of.get(id(behaviour))
        if phase is not None:
            self.ms[phase] += (now - self.last) * 1e3
            started = self._compute.started
            for index in range(self._next_compute, started):
                self.compute_phase[index] = phase
            self._next_compute = started
        self.last = now
        if self._status.get(id(behaviour)) is not behaviour.status:
            self._status[id(behaviour)] = behaviour.status
            self.changed = True


    def with_compute(self) -> dict[str, float]:
        """The phases with each compute Job's worker time added to the phase of the leaf that started it."""
        self._compute.wait()
        ms = dict(self.ms)
        for index, phase in self.compute_phase.items():
            ms[phase] += self._compute.spent_ms[index]
        return ms


def _behaviour_names() -> dict[type, str]:
    """Leaf class -> the short name trees use for it."""
    from frida_bt.behaviours.base import BEHAVIOURS

    return {cls: name for name, cls in BEHAVIOURS.items()}


def run(tree: str | Path | Any, params: Mapping[str, Any] | None = None, options: RunOptions | None = None,
        /, **fields: Any) -> RunResult:
    """Run a tree to completion and return its result.

    Args:
        tree: a tree file, or a TreeRoot from :func:`load_tree` (then ``params`` must be empty).
        params: the tree's params, typed.
        options: how to run it (:class:`~frida_bt.run_options.RunOptions`: the backends, seed,
            cancel, trace, record, time limit, ...); default all defaults (the sim).
        **fields: RunOptions fields by name, over ``options``: ``run(path, params, backends="fake", seed=3)``.

    Returns:
        The :class:`RunResult`.

    Raises:
        TreeConfigError: the tree or its params are wrong.
        UsageError: an unknown backend, scene or option, a backend missing for a leaf, bad flags.
    """
    from frida_bt.recording import NullRecorder
    from frida_bt.trace import Trace

    opts = RunOptions.of(options, **fields)
    root = tree if not isinstance(tree, (str, Path)) else load_tree(tree, search_path=opts.search_path,
                                                                       **dict(params or {}))
    if root is tree and params:
        raise UsageError("params go to load_tree() when run() is given a loaded tree")
    recorder = _recorder(opts.record)
    bundle = _backends(opts, recorder)
    tracer = Trace(opts.trace) if isinstance(opts.trace, (str, Path)) else opts.trace
    try:
        _check_script(bundle.script, root)
        if tracer is None and opts.record is not None:
            tracer = Trace(None, timings=False)  # the recording's tree status comes from the trace's visitor
        if opts.record is not None:
            from frida_bt.scene_recording import observe_scene

            observe_scene(tracer, bundle.recorder, bundle)  # the scene: the backends' values and the world, per tick
        header = _header(tree, root, opts, params) if tracer is not None else {}
        result = _run_loop(root, bundle, tracer, opts, header=header, params=params)
    finally:
        if tracer is not None and tracer is not opts.trace:
            tracer.close()
        if recorder is not None and not isinstance(recorder, NullRecorder):
            recorder.close()
        if opts.owns_backends:  # what the run built, it ends: the sim's physics client, the ros2 backend's node
            bundle.close()
        if root is not tree:  # the run loaded the tree: its blackboard keys and clients go with it
            from frida_bt.blackboard.access import release

            release(root.namespace)
    return result


def _recorder(record: str | Path | Recorder | None) -> Recorder | None:
    """The run's recorder: a rerun file for a path, the given one, or None (the bundle's NullRecorder)."""
    if isinstance(record, (str, Path)):
        from frida_bt.recording import RerunRecorder

        return RerunRecorder(record)
    return record


def _backends(opts: RunOptions, recorder: Recorder | None) -> Backends:
    """Build the run's bundle (a name), or complete the caller's; with the run's recorder and clock."""
    from frida_bt.backends import complete, make_backends

    if isinstance(opts.backends, str):
        bundle = make_backends(opts.backends, opts.for_backends(recorder))
    else:
        bundle = complete(opts.backends, seed=opts.seed, recorder=recorder)
    return bundle.replace(clock=opts.clock) if opts.clock is not None else bundle


def _run_loop(root: Any, bundle: Backends, tracer: Any, opts: RunOptions, *, header: dict[str, Any],
              params: Mapping[str, Any] | None) -> RunResult:
    tapped = Backends.of(tracer.wrap_backends(bundle)) if tracer is not None else bundle
    loop = _Loop(root, tapped, tracer, raw=bundle)
    loop.after_cancel = opts.after_cancel
    loop.params = _params_json(params)  # the oracle judges the run's objects, traced or not
    loop.start(opts.inputs, header={"tree": root.name, "seed": opts.seed, **header})
    try:
        failure = loop.spin(opts.cancel, opts.max_sim_time, opts.realtime, opts.on_tick)
    finally:
        _make_safe(loop.bt, root, loop.backends)
    return loop.result(failure, opts.seed)


class _Loop:
    """One run's tick loop: the tree, its backends, clock, trace and timings."""

    def __init__(self, root: Any, backends: Backends, tracer: Any, raw: Backends) -> None:
        self.root, self.backends, self.tracer = root, backends, tracer
        self.raw = raw
        """The backends without the trace's taps: reading the robot's state is not a call of the run."""
        assert backends.clock is not None, "complete() gives every bundle a clock"
        self.clock: Clock = backends.clock
        self.world, self.recorder = backends.world, backends.recorder
        self.period = float(getattr(self.world, "control_period", CONTROL_PERIOD))
        self.bt = py_trees.trees.BehaviourTree(root)
        self.phases = _Phases(root)
        self.bt.add_visitor(self.phases)
        self.failures = FailureChain()
        self.bt.add_visitor(self.failures)
        self.after_cancel = HOLD
        self.view = TickView(self.bt, root)
        self.wall0 = self.t0 = self.world_ms = 0.0
        self.params: dict[str, Any] = {}

    def start(self, inputs: Mapping[str, Any] | None, header: dict[str, Any]) -> None:
        """Set the tree up with the backends, write the inputs, start the clocks."""
        if self.tracer is not None:
            self.tracer.attach(self.bt, self.root, getattr(self.root, "namespace", "/"))
        self.bt.setup(**self.backends)
        if inputs:
            self.root.set_inputs(dict(inputs))
        if self.tracer is not None:
            self.tracer.begin(**header)
        self.wall0, self.t0 = time.perf_counter(), self.clock.now()

    def spin(self, cancel: Cancel, max_sim_time: float, realtime: bool,
             on_tick: Callable[[TickView], None] | None) -> Failure | None:
        """Tick until the tree ends; return the runtime's own failure (canceled, timed out) or None.

        At ``max_sim_time`` the running leaves fail with TIMEOUT and the tree gets :data:`SAFE_STOP_S`
        more to run its own failure handling (its safe pose); then the run stops where it is.
        """
        name = self.root.name
        limit: Failure | None = None
        end = max_sim_time
        while True:
            if limit is None and _canceled(cancel):
                canceled = Failure(FailureKind.CANCELED, "CANCELED", "the run was canceled", name)
                if self.after_cancel == HOLD:
                    return canceled  # the arm stops where it is
                limit = canceled
                self._expire_running(limit)  # the tree's own way to its safe pose, as at the time limit
                end = self.clock.now() - self.t0 + SAFE_STOP_S
            now = self.clock.now() - self.t0
            try:
                self._tick(now)
            except Exception as e:  # noqa: BLE001 - a bug, not a fault (leaves catch those): end the run unretried
                if os.environ.get(RAISE_BUGS_ENV, "") not in ("", "0"):
                    raise
                return _internal_error(e, name)
            if on_tick is not None:
                on_tick(self.view)
            if self.root.status in (Status.SUCCESS, Status.FAILURE):
                return limit
            if now + self.period > end + 1e-9:  # the next tick would start past the limit
                if limit is not None:
                    return limit  # the tree's failure handling did not end in time either: stop here
                limit = Failure(FailureKind.TIMEOUT, "TIMEOUT", f"no result within {max_sim_time:g} s", name)
                self._expire_running(limit)
                end = now + SAFE_STOP_S
            self.world_ms += _advance(self.clock, self.world, self.period, realtime, self.wall0, self.t0)

    def _expire_running(self, limit: Failure) -> None:
        """Put every leaf in the safe stop (see :class:`frida_bt.behaviours.base.Action`)."""
        reason = Failure(limit.kind, limit.code, f"{limit.message}: the run's safe stop")
        for node in _actions(self.root):
            node.safe_stop(reason)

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
        name = _status_name(status, failure)
        if status is Status.FAILURE and failure is None:
            failure = self.failures.cause() or root.last_failure() or Failure(
                FailureKind.EXECUTION, "UNKNOWN", "the tree failed without a reason", root.name)
        ms = self.phases.with_compute()
        if self.world is not None:
            ms["world.step"] = self.world_ms
        result = RunResult(
            status=name, failure=failure,
            outputs=dict(root.outputs()), ticks=self.view.tick, sim_time_s=self.clock.now() - self.t0,
            wall_time_s=time.perf_counter() - self.wall0, phases=ms, seed=seed,
            oracle=_oracle(self.world, name, self.params),
            robot_state=robot_state(self.raw), failures=tuple(self.failures.chain()),
        )
        if self.tracer is not None:
            self.tracer.end(**result.to_json(timings=self.tracer.timings))
        self.recorder.set_time(result.sim_time_s)
        self.recorder.log_text("run", result.status + (f" {failure.code} at {failure.node}: {failure.message}"
                                                       if failure else ""))
        return result


def _check_script(script: Any, root: Any) -> None:
    """A failure script's node entries must name nodes of this tree (UsageError with did-you-mean)."""
    from frida_bt.behaviours.base import Leaf

    if script is not None:
        leaves = [n.caller() for n in root.iterate() if isinstance(n, Leaf)]
        script.check_nodes([(c.path, c.leaf) for c in leaves])


def robot_state(backends: Mapping[str, Any]) -> dict[str, Any] | None:
    """Where the arm is and what the gripper reports: joints, the named pose it is at (or None) and the
    nearest one with its largest joint error, the gripper's opening and contact.  None without a motion backend."""
    bundle = Backends.of(backends)
    if not bundle.has("motion") or not hasattr(bundle.motion, "joints"):  # a test's minimal motion
        return None
    motion, gripper = bundle.motion, bundle.gripper if bundle.has("gripper") else None
    script = bundle.script
    if script is not None:  # a look at the robot, not a call of the run: it uses up no scripted outcome
        with script.unscripted():
            return _read_robot_state(motion, gripper)
    return _read_robot_state(motion, gripper)


def _read_robot_state(motion: Any, gripper: Any) -> dict[str, Any]:
    from frida_bt.constants import NAMED_POSES

    try:
        joints = tuple(float(q) for q in motion.joints())
    except BackendError as e:  # a robot that cannot be read (a lost server): say so, keep the result
        return {"joints": None, "at_pose": None, "unknown": f"{e.failure.code}: {e.failure.message}"}
    errors = {name: max(abs(a - b) for a, b in zip(joints, pose, strict=False)) for name, pose in NAMED_POSES.items()
              if len(pose) == len(joints)}
    nearest = min(errors, key=errors.__getitem__) if errors else None
    state: dict[str, Any] = {
        "joints": [round(q, 4) for q in joints],
        "at_pose": nearest if nearest is not None and errors[nearest] <= AT_POSE_RAD else None,
        "nearest_pose": nearest, "nearest_pose_error_rad": round(errors[nearest], 4) if nearest else None,
    }
    if gripper is not None and hasattr(gripper, "state"):
        try:
            g = gripper.state()
        except BackendError as e:
            state["gripper"] = {"unknown": f"{e.failure.code}: {e.failure.message}"}
        else:
            state["gripper"] = {"width_m": round(float(g.width), 4), "contact": bool(g.contact),
                                "closed": bool(g.closed)}
    return state


def _internal_error(exc: Exception, root_name: str) -> Failure:
    """The run's failure for a bug: its exception, at the innermost behaviour it was raised under."""
    from frida_bt.behaviours.base import node_path

    node = None
    for frame, _ in traceback.walk_tb(exc.__traceback__):
        candidate = frame.f_locals.get("self")
        if isinstance(candidate, py_trees.behaviour.Behaviour):
            node = candidate
    where = traceback.extract_tb(exc.__traceback__)[-1]
    message = f"{type(exc).__name__}: {exc} ({Path(where.filename).name}:{where.lineno})"
    return Failure(FailureKind.EXECUTION, Code.INTERNAL_ERROR, message, node_path(node) if node else root_name)


def _status_name(status: Status, own_failure: Failure | None) -> str:
    """SUCCESS, FAILURE, or CANCELED when the runtime itself stopped the run on a cancel."""
    if status is Status.SUCCESS:
        return "SUCCESS"
    return CANCELED if own_failure is not None and own_failure.kind is FailureKind.CANCELED else "FAILURE"


def _advance(clock: Clock, world: Any, period: float, realtime: bool, wall0: float, t0: float) -> float:
    """Move time on by one period; return the wall ms spent stepping the world."""
    ms = 0.0
    if compute_holds_time():
        return ms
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


def _actions(root: Any) -> list[Any]:
    from frida_bt.behaviours.base import Action

    return [n for n in root.iterate() if isinstance(n, Action)]


def compute_holds_time() -> bool:
    """Wait (wall time) for running compute Jobs; return True when time must not advance before the next tick.

    The sim's rule: a compute Job takes no sim time.  Physics and the sim clock stand still from the
    tick that starts it to the tick that polls its result, so a run's ticks, sim times and trace are
    the same however long the computation took on this machine (``jobs.ComputeWorker``).
    """
    from frida_bt.backends.jobs import COMPUTE

    COMPUTE.wait()
    return COMPUTE.holding()


def _make_safe(bt: py_trees.trees.BehaviourTree, root: Any, backends: Backends) -> None:
    """Stop the tree (cancelling running Jobs) and the arm; a safe stop ends with the run."""
    if root.status is Status.RUNNING:
        root.stop(Status.INVALID)
    for node in _actions(root):
        node.safe_stop(None)
    if backends.has("motion"):
        backends.motion.stop()
    bt.shutdown()


def _canceled(cancel: Cancel) -> bool:
    if cancel is None:
        return False
    if isinstance(cancel, threading.Event):
        return cancel.is_set()
    return bool(cancel())


def _oracle(world: Any, status: str, params: dict[str, Any]) -> dict[str, Any] | None:
    if world is None or not hasattr(world, "oracle"):
        return None
    return dict(world.oracle(status=status, params=params))


def _header(tree: Any, root: Any, opts: RunOptions, params: Mapping[str, Any] | None) -> dict[str, Any]:
    """The trace's start record fields: what ran and the options a replay needs (frida_bt.trace.run_options)."""
    from frida_bt.trace import run_options

    return run_options(tree, root, backend=opts.backend_name(), params=_params_json(params), scene=opts.scene,
                       inject=opts.inject, max_sim_time=opts.max_sim_time, search_path=opts.search_path,
                       inputs=opts.inputs, realtime=opts.realtime, gui=opts.gui)


def _params_json(params: Mapping[str, Any] | None) -> dict[str, Any]:
    from frida_bt.result import jsonable

    return {k: jsonable(v) for k, v in (params or {}).items()}
