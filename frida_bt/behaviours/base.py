"""The behaviour contract every leaf follows.

A leaf declares, as class attributes, what validation needs without running
anything: its ``Params`` (a frozen dataclass), its input and output
``Port``s (each with a default blackboard key, and typed by it: a class
attribute ``CLUSTER = Port("cluster", keys.CLUSTER)`` makes ``self.read(self.CLUSTER)``
a Cluster), the ``resources`` it commands (arm, gripper, camera) and the
backends it ``needs``.  ``__init__`` is cheap and offline so every tree builds
and renders without a simulator; ``setup(**backends)`` receives the backends
(kept as ``self.backends``, a typed :class:`~frida_bt.backends.bundle.Backends`); ``initialise()`` starts a Job,
``update()`` polls it and never blocks, ``terminate()`` cancels it.

Failures are data: a failing leaf records a :class:`Failure` on itself and
under the run's ``last_failure`` key.  Only the faults of the world and of the
wiring are data (:data:`FAULTS`: a :class:`BackendError`, a missing input); any
other exception is a bug in our own code and leaves ``tick()``, so no recovery
branch retries it (the runtime ends the run with ``INTERNAL_ERROR``, or raises).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from typing import Any, ClassVar, Generic, TypeVar, cast

import py_trees
from py_trees.common import Status

from frida_bt.backends.base import Job, JobStatus
from frida_bt.backends.bundle import BackendMissing, Backends
from frida_bt.backends.caller import Caller, calling
from frida_bt.blackboard.access import MissingInput, PortAccess
from frida_bt.blackboard.keys import LAST_FAILURE, Key
from frida_bt.clock import Clock, WallClock
from frida_bt.errors import BackendError
from frida_bt.registry import Registry
from frida_bt.types import Code, Failure, FailureKind

T = TypeVar("T")

NO_BACKENDS = Backends()
"""A leaf's backends before setup(): every task backend absent."""

BEHAVIOURS: Registry[type[Leaf]] = Registry("behaviour", entry_point_group="frida_bt.behaviours")
"""Every leaf by the short name trees use (``detect``, ``move_joints``, ...)."""

RESOURCES = frozenset({"arm", "gripper", "camera"})
BACKEND_NAMES = ("perception", "grasping", "placing", "motion", "gripper", "world")

DEADLINE_S = {
    # Seconds on the run's clock (sim time on the sim and the fakes) that one backend call of a leaf
    # may take before the leaf cancels it and fails with TIMEOUT.  Each is many times what the call
    # takes when it works, so only a hung call reaches it; a tree's own `timeout` decorators stay the
    # tight limits where the task knows better.
    "perception": 30.0,  # FRIDA's detector and cloud services answer in 1-3 s
    "grasping": 120.0,   # GPD on the robot takes up to ~20 s per cluster
    "placing": 60.0,     # the heatmap search over a table's cells, a few seconds
    "motion": 120.0,     # planning (a few s of budget) plus the longest move or sweep at half speed
    "gripper": 15.0,     # the xArm gripper opens or closes in under 2 s
}
"""The default deadline of a leaf's call by the backend it needs (the longest when it needs several).
A leaf overrides it with its ``deadline`` param."""


@dataclasses.dataclass(frozen=True)
class NoParams:
    """Params of a leaf that takes none."""


def param(default: Any = dataclasses.MISSING, *, doc: str = "", min: float | None = None,
          max: float | None = None, choices: tuple[Any, ...] | None = None, refers: str = "") -> Any:
    """Declare a Params field with its doc and allowed range; no default means required.

    ``refers``: what the field's text names, checked by ``validate``: ``"code"`` a registered
    failure code (:mod:`frida_bt.codes`), ``"node"`` the name of a node of the expanded tree.
    """
    meta = {"doc": doc, "min": min, "max": max, "choices": choices, "refers": refers}
    if isinstance(default, (list, dict, set)):
        raise TypeError("param defaults must be immutable: use a tuple")
    return dataclasses.field(default=default, metadata=meta)


@dataclasses.dataclass(frozen=True)
class Port(Generic[T]):
    """A named blackboard input or output of a leaf, wired to ``key`` unless the tree remaps it.

    Typed by its key: ``Leaf.read(port)`` returns a ``T`` and ``Leaf.write(port, value)`` takes one.
    """

    name: str
    key: Key[T]
    required: bool = True
    doc: str = ""


class Leaf(py_trees.behaviour.Behaviour):
    """Base of all frida leaves: params, ports, resources, failure recording."""

    Params: ClassVar[type] = NoParams
    inputs: ClassVar[tuple[Port[Any], ...]] = ()
    outputs: ClassVar[tuple[Port[Any], ...]] = ()
    resources: ClassVar[frozenset[str]] = frozenset()
    needs: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str, params: Any = None, *, namespace: str = "/frida",
                 wiring: Mapping[str, str] | None = None) -> None:
        """Build offline: ``wiring`` maps port names to blackboard key names (default: the port's key)."""
        super().__init__(name)
        self.params = params if params is not None else self.Params()
        wiring = dict(wiring or {})
        reads = {p.name: (wiring.get(p.name, p.key.name), p.key) for p in self.inputs}
        writes = {p.name: (wiring.get(p.name, p.key.name), p.key) for p in self.outputs}
        writes["_last_failure"] = (LAST_FAILURE.name, LAST_FAILURE)
        self.ports = PortAccess(name, namespace, reads, writes)
        self.failure: Failure | None = None
        self.clock: Clock = WallClock()
        self.backends: Backends = NO_BACKENDS
        self._caller: Caller | None = None

    def iterate(self, direct_descendants: bool = False) -> Iterator[py_trees.behaviour.Behaviour]:
        """Yield this leaf: what py_trees' own iterate yields for a node without children.

        py_trees walks every node of a tree on every tick (``BehaviourTree.tick``, for its
        visitors), and that walk cost more on pick's loaded tree than on the same tree of py_trees
        built-ins (``bench tick --breakdown``, ``tree_walk``: 65-90 us of a 450-650 us tick; likely
        its 40 leaf classes against a few, and nodes allocated among their ports and params).
        Leaves are most of the nodes; not looking at their empty child lists brought it to 3-12 us.
        """
        yield self

    # ------------------------------------------------------------------ lifecycle
    def setup(self, **kwargs: Any) -> None:
        """Take the backends from the tree's setup kwargs (``tree.setup(**bundle)``); check the ones it needs."""
        bundle = Backends.of(kwargs)
        missing = [n for n in self.needs if not bundle.has(n)]
        if missing:
            raise BackendMissing(f"behaviour '{self.name}' needs backend(s) {', '.join(missing)}")
        self.backends = bundle
        self.clock = bundle.clock or self.clock

    def read(self, port: Port[T]) -> T:
        """Return the value wired to input ``port``; MissingInput when nothing has written it."""
        # set() checks every value against its key's type, so what is read is a T
        return cast(T, self.ports.get(port.name))

    def write(self, port: Port[T], value: T) -> None:
        """Write ``value`` to output ``port`` (TypeError when it is not of the port's type)."""
        self.ports.set(port.name, value)

    def fail(self, failure: Failure) -> Status:
        """Record ``failure`` against this node and return FAILURE."""
        self.failure = failure.at(self.path())
        self.feedback_message = f"{failure.code}: {failure.message}"
        self.ports.set("_last_failure", self.failure)
        return Status.FAILURE

    def path(self) -> str:
        """Return the node's stable path from the root, e.g. 'pick/detect_retry/detect'."""
        return node_path(self)

    def caller(self) -> Caller:
        """This node as the caller of its backends (for failure scripts that name nodes)."""
        if self._caller is None:
            names = {cls: name for name, cls in BEHAVIOURS.items()}
            self._caller = Caller(self.path(), names.get(type(self), type(self).__name__))
        return self._caller


def node_path(node: py_trees.behaviour.Behaviour) -> str:
    """Return a node's path of names from its tree file's root node.

    A loaded tree's ``TreeRoot`` wrapper (``is_tree_root``) and any host tree
    above it are not part of it, so paths match validation marks, renders and traces.
    """
    names = []
    current: py_trees.behaviour.Behaviour | None = node
    while current is not None and not getattr(current, "is_tree_root", False):
        names.append(current.name)
        current = current.parent
    return "/".join(reversed(names))


FAULTS = (BackendError, MissingInput)
"""The exceptions a leaf turns into its Failure: a backend's typed fault, an input not yet written."""


def failure_from(exc: BackendError | MissingInput) -> Failure:
    """Turn a fault (one of :data:`FAULTS`) raised while starting or finishing work into a Failure."""
    if isinstance(exc, BackendError):
        return exc.failure
    return Failure(FailureKind.PRECONDITION, Code.MISSING_INPUT, str(exc))


def _with_deadline(params_cls: type) -> type:
    """Return ``params_cls`` extended by a ``deadline`` param (or as it is when it has one)."""
    if "deadline" in {f.name for f in dataclasses.fields(params_cls)}:
        return params_cls
    defaults = ", ".join(f"{name} {seconds:g}" for name, seconds in DEADLINE_S.items())
    field = param(0.0, doc=f"seconds on the run's clock before the call fails TIMEOUT; 0: the default for its "
                           f"backend ({defaults})", min=0.0)
    return dataclasses.make_dataclass(params_cls.__name__, [("deadline", float, field)], bases=(params_cls,),
                                      frozen=True, namespace={"__module__": params_cls.__module__,
                                                              "__doc__": params_cls.__doc__})


class Action(Leaf):
    """A leaf that starts a backend Job and polls it, within a deadline.

    Subclasses implement ``start()`` (return a Job) and optionally
    ``finish(value)`` (write outputs; return a Failure to fail a postcondition).
    A leaf that needs a backend gets a ``deadline`` param (default from
    :data:`DEADLINE_S`): a Job still running after it is canceled and the leaf
    fails with TIMEOUT.

    Past the run's own time limit the runtime puts the tree in its safe stop
    (:meth:`safe_stop`; also on a cancel with ``after_cancel='safe_pose'``):
    the running call fails with the stop's reason (TIMEOUT, CANCELED), and from then on
    only leaves that make the robot safe (``safe_stop_step``: a move to a
    named pose, clearing the planning scene) start; any other fails at once, so
    the tree falls through to its own failure handling.
    """

    safe_stop_step: ClassVar[bool] = False
    """Whether this leaf still runs in a safe stop (it moves the robot toward a safe, known state)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if any(n in DEADLINE_S for n in cls.needs):
            cls.Params = _with_deadline(cls.Params)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._job: Job[Any] | None = None
        self._early: Failure | None = None
        self._deadline = float("inf")
        self._stopping: Failure | None = None

    def deadline_s(self) -> float:
        """Seconds this leaf's call may run: its ``deadline`` param, else the default of its backend."""
        own = float(getattr(self.params, "deadline", 0.0) or 0.0)
        if own > 0:
            return own
        return max((DEADLINE_S[n] for n in self.needs if n in DEADLINE_S), default=float("inf"))

    def safe_stop(self, failure: Failure | None) -> None:
        """Enter (a Failure: the reason) or leave (None) the run's safe stop; see the class doc."""
        self._stopping = failure

    def start(self) -> Job[Any]:
        """Start the work and return its Job."""
        raise NotImplementedError

    def finish(self, value: Any) -> Failure | None:
        """Handle the Job's value; return a Failure to turn success into FAILURE."""
        return None

    def initialise(self) -> None:
        """Start a fresh Job; a fault starting it fails the node on the first update."""
        self.failure, self._early, self._job = None, None, None
        self._deadline = self.clock.now() + self.deadline_s()
        if self._stopping is not None and not self.safe_stop_step:
            self._early = self._stopping
            return
        try:
            with calling(self.caller()):
                self._job = self.start()
        except FAULTS as e:
            self._early = failure_from(e)

    def update(self) -> Status:
        """Poll the Job; never blocks."""
        if self._early is not None:
            return self.fail(self._early)
        if self._job is None:
            raise RuntimeError(f"{self.path()}: updated without a Job (start() returned none)")
        with calling(self.caller()):  # a chain of Jobs starts its later steps while polled
            status = self._job.poll()
        if status is JobStatus.RUNNING:
            late = self._late()
            if late is not None:
                job, self._job = self._job, None
                job.cancel()
                return self.fail(late)
            self.feedback_message = f"{self._job.name}: running"
            return Status.RUNNING
        job, self._job = self._job, None
        if status is not JobStatus.SUCCEEDED:
            return self.fail(job.failure or Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR,
                                                    f"{job.name} {status.value} without a reason"))
        try:
            problem = self.finish(job.result())
        except FAULTS as e:
            problem = failure_from(e)
        if problem is not None:
            return self.fail(problem)
        self.feedback_message = f"{job.name}: done"
        return Status.SUCCESS

    def _late(self) -> Failure | None:
        if self._stopping is not None and not self.safe_stop_step:
            return self._stopping
        if self.clock.now() < self._deadline - 1e-9:
            return None
        return Failure(FailureKind.TIMEOUT, Code.TIMEOUT,
                       f"{self._job.name if self._job else 'the call'} still running after its "
                       f"{self.deadline_s():g} s deadline; canceled")

    def terminate(self, new_status: Status) -> None:
        """Cancel a Job still running (preempted); idempotent."""
        if self._job is not None:
            job, self._job = self._job, None
            job.cancel()


class Condition(Leaf):
    """A leaf that checks something synchronously: SUCCESS, or FAILURE with a reason."""

    def check(self) -> Failure | None:
        """Return None when the condition holds, else why not."""
        raise NotImplementedError

    def update(self) -> Status:
        """Evaluate ``check()`` once per tick."""
        self.failure = None
        try:
            with calling(self.caller()):
                problem = self.check()
        except FAULTS as e:
            problem = failure_from(e)
        return Status.SUCCESS if problem is None else self.fail(problem)
