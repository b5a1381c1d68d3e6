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

from frida_bt.clock import Clock, SimClock
from frida_bt.errors import BackendError, UsageError
from frida_bt.failures import FailureChain
from frida_bt.result import CANCELED, RunResult
from frida_bt.types import Code, Failure, FailureKind

__all__ = ["RunResult", "TickView", "load_tree", "run"]

CONTROL_PERIOD = 0.02
"""Seconds of sim time per tick when the world does not say (50 Hz, the arm's control rate)."""

TREE_PHASE = "tree"
"""The phase of composites, decorators and the TreeRoot: the tree's own overhead."""

RAISE_BUGS_ENV = "FRIDA_BT_RAISE_BUGS"
"""Set to 1 (the test suite does) and a bug in our own code raises out of :func:`run`, after the
safe stop, instead of ending the run as ``INTERNAL_ERROR``."""

MAX_SIM_TIME = 600.0
"""Default limit on a run's clock time, seconds; the run fails with TIMEOUT past it."""

SAFE_STOP_S = 60.0
"""Clock seconds the tree's own failure handling (its safe pose) gets after the run's time limit: the
leaves running at the limit fail with TIMEOUT and the tree goes on; a move to nav_pose takes under 10 s."""

AT_POSE_RAD = 0.02
"""An arm within this of a named pose in every joint is at that pose (the sim tracks to ~1 mrad)."""

HOLD, SAFE_POSE = "hold", "safe_pose"
"""What a canceled run does (``run(after_cancel=...)``): stop the arm where it is at once, or let the
tree's own failure handling take it to its safe pose (within SAFE_STOP_S), as at the time limit."""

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


def run(tree: str | Path | Any, params: Mapping[str, Any] | None = None, *,
        backends: str | Mapping[str, Any] = "sim", clock: Clock | None = None, seed: int = 0,
        cancel: Cancel = None, inputs: Mapping[str, Any] | None = None, max_sim_time: float = MAX_SIM_TIME,
        trace: Any = None, record: Any = None, realtime: bool = False, scene: str | None = None,
        gui: bool = False, inject: str | None = None, search_path: Sequence[str | Path] = (),
        on_tick: Callable[[TickView], None] | None = None, after_cancel: str = HOLD) -> RunResult:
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
        after_cancel: ``'hold'`` (default): a cancel stops the arm where it is at the next tick;
            ``'safe_pose'``: the running calls fail and the tree's failure handling takes the arm to
            its safe pose first (the result is CANCELED either way).

    Returns:
        The :class:`RunResult`.

    Raises:
        TreeConfigError: the tree or its params are wrong.
        UsageError: an unknown backend or scene, a backend missing for a leaf, bad flags.
    """
    from frida_bt.backends import complete, make_backends
    from frida_bt.recording import NullRecorder
    from frida_bt.trace import Trace

    if after_cancel not in (HOLD, SAFE_POSE):
        raise UsageError(f"after_cancel must be '{HOLD}' or '{SAFE_POSE}', got {after_cancel!r}")
    root = tree if not isinstance(tree, (str, Path)) else load_tree(tree, search_path=search_path, **dict(params or {}))
    if root is tree and params:
        raise UsageError("params go to load_tree() when run() is given a loaded tree")
    owned = isinstance(backends, str)
    kwargs = (make_backends(backends, seed=seed, scene=scene, gui=gui, inject=inject) if owned
              else complete(dict(backends), seed=seed))
    _check_script(kwargs.get("script"), root)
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
        result = _run_loop(root, kwargs, tracer, cancel=cancel, after_cancel=after_cancel, inputs=inputs,
                           max_sim_time=max_sim_time, realtime=realtime, seed=seed, on_tick=on_tick,
                           header=_header(tree, root, backends if owned else "custom", params, scene=scene,
                                          inject=inject, max_sim_time=max_sim_time, search_path=search_path,
                                          inputs=inputs, realtime=realtime, gui=gui) if tracer is not None else {},
                           params=params)
    finally:
        if tracer is not None and tracer is not trace:
            tracer.close()
        if record is not None and not isinstance(recorder, NullRecorder):
            recorder.close()
        if owned:  # what the run built, it ends: the sim's physics client, the ros2 backend's node
            for name in ("world", "ros2_node"):
                if kwargs.get(name) is not None:
                    kwargs[name].close()
        if root is not tree:  # the run loaded the tree: its blackboard keys and clients go with it
            from frida_bt.blackboard.access import release

            release(root.namespace)
    return result


def _run_loop(root: Any, kwargs: dict[str, Any], tracer: Any, *, cancel: Cancel, after_cancel: str,
              inputs: Mapping[str, Any] | None, max_sim_time: float, realtime: bool, seed: int, on_tick: Callable[[TickView], None] | None,
              header: dict[str, Any], params: Mapping[str, Any] | None) -> RunResult:
    loop = _Loop(root, tracer.wrap_backends(kwargs) if tracer is not None else kwargs, tracer, raw=kwargs)
    loop.after_cancel = after_cancel
    loop.params = _params_json(params)  # the oracle judges the run's objects, traced or not
    loop.start(inputs, header={"tree": root.name, "seed": seed, **header})
    try:
        failure = loop.spin(cancel, max_sim_time, realtime, on_tick)
    finally:
        _make_safe(loop.bt, root, loop.kwargs)
    return loop.result(failure, seed)


class _Loop:
    """One run's tick loop: the tree, its backends, clock, trace and timings."""

    def __init__(self, root: Any, kwargs: dict[str, Any], tracer: Any, raw: dict[str, Any]) -> None:
        self.root, self.kwargs, self.tracer = root, kwargs, tracer
        self.raw = raw
        """The backends without the trace's taps: reading the robot's state is not a call of the run."""
        self.clock, self.world, self.recorder = kwargs["clock"], kwargs.get("world"), kwargs["recorder"]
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
        self.bt.setup(**self.kwargs)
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
    motion, gripper = backends.get("motion"), backends.get("gripper")
    if motion is None or not hasattr(motion, "joints"):
        return None
    script = backends.get("script")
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


def _make_safe(bt: py_trees.trees.BehaviourTree, root: Any, kwargs: Mapping[str, Any]) -> None:
    """Stop the tree (cancelling running Jobs) and the arm; a safe stop ends with the run."""
    if root.status is Status.RUNNING:
        root.stop(Status.INVALID)
    for node in _actions(root):
        node.safe_stop(None)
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


def _oracle(world: Any, status: str, params: dict[str, Any]) -> dict[str, Any] | None:
    if world is None or not hasattr(world, "oracle"):
        return None
    return dict(world.oracle(status=status, params=params))


def _header(tree: Any, root: Any, backend: str, params: Mapping[str, Any] | None, **options: Any) -> dict[str, Any]:
    """The trace's start record fields: what ran and the options a replay needs (frida_bt.trace.run_options)."""
    from frida_bt.trace import run_options

    return run_options(tree, root, backend=backend, params=_params_json(params), **options)


def _params_json(params: Mapping[str, Any] | None) -> dict[str, Any]:
    from frida_bt.result import jsonable

    return {k: jsonable(v) for k, v in (params or {}).items()}
