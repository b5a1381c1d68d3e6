"""The behaviour contract every leaf follows.

A leaf declares, as class attributes, what validation needs without running
anything: its ``Params`` (a frozen dataclass), its input and output
``Port``s (each with a default blackboard key), the ``resources`` it commands
(arm, gripper, camera) and the backends it ``needs``.  ``__init__`` is cheap
and offline so every tree builds and renders without a simulator;
``setup(**backends)`` receives the backends; ``initialise()`` starts a Job,
``update()`` polls it and never blocks, ``terminate()`` cancels it.

Failures are data: a failing leaf records a :class:`Failure` on itself and
under the run's ``last_failure`` key, and no exception leaves ``tick()``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

import py_trees
from py_trees.common import Status

from frida_bt.backends.base import Job, JobStatus
from frida_bt.blackboard.access import MissingInput, PortAccess
from frida_bt.blackboard.keys import LAST_FAILURE, Key
from frida_bt.clock import Clock, WallClock
from frida_bt.errors import BackendError, FridaError
from frida_bt.registry import Registry
from frida_bt.types import Code, Failure, FailureKind

BEHAVIOURS: Registry[type[Leaf]] = Registry("behaviour", entry_point_group="frida_bt.behaviours")
"""Every leaf by the short name trees use (``detect``, ``move_joints``, ...)."""

RESOURCES = frozenset({"arm", "gripper", "camera"})
BACKEND_NAMES = ("perception", "grasping", "placing", "motion", "gripper", "world")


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
class Port:
    """A named blackboard input or output of a leaf, wired to ``key`` unless the tree remaps it."""

    name: str
    key: Key
    required: bool = True
    doc: str = ""


class BackendMissing(FridaError):
    """A leaf's setup() did not receive a backend it needs."""


class Leaf(py_trees.behaviour.Behaviour):
    """Base of all frida leaves: params, ports, resources, failure recording."""

    Params: ClassVar[type] = NoParams
    inputs: ClassVar[tuple[Port, ...]] = ()
    outputs: ClassVar[tuple[Port, ...]] = ()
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
        self.backends: dict[str, Any] = {}

    # ------------------------------------------------------------------ lifecycle
    def setup(self, **kwargs: Any) -> None:
        """Take the backends this leaf needs from the tree's setup kwargs."""
        missing = [n for n in self.needs if kwargs.get(n) is None]
        if missing:
            raise BackendMissing(f"behaviour '{self.name}' needs backend(s) {', '.join(missing)}")
        self.backends = {n: kwargs[n] for n in self.needs}
        self.clock = kwargs.get("clock") or self.clock

    def fail(self, failure: Failure) -> Status:
        """Record ``failure`` against this node and return FAILURE."""
        self.failure = failure.at(self.path())
        self.feedback_message = f"{failure.code}: {failure.message}"
        self.ports.set("_last_failure", self.failure)
        return Status.FAILURE

    def path(self) -> str:
        """Return the node's stable path from the root, e.g. 'pick/detect_retry/detect'."""
        return node_path(self)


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


def failure_from(exc: BaseException) -> Failure:
    """Turn an exception raised while starting or finishing work into a Failure."""
    if isinstance(exc, BackendError):
        return exc.failure
    if isinstance(exc, MissingInput):
        return Failure(FailureKind.PRECONDITION, Code.MISSING_INPUT, str(exc))
    return Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"{type(exc).__name__}: {exc}")


class Action(Leaf):
    """A leaf that starts a backend Job and polls it.

    Subclasses implement ``start()`` (return a Job) and optionally
    ``finish(value)`` (write outputs; return a Failure to fail a postcondition).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._job: Job[Any] | None = None
        self._early: Failure | None = None

    def start(self) -> Job[Any]:
        """Start the work and return its Job."""
        raise NotImplementedError

    def finish(self, value: Any) -> Failure | None:
        """Handle the Job's value; return a Failure to turn success into FAILURE."""
        return None

    def initialise(self) -> None:
        """Start a fresh Job; a fault starting it fails the node on the first update."""
        self.failure, self._early, self._job = None, None, None
        try:
            self._job = self.start()
        except Exception as e:  # noqa: BLE001 - recorded as a Failure, never raised from tick()
            self._early = failure_from(e)

    def update(self) -> Status:
        """Poll the Job; never blocks."""
        if self._early is not None or self._job is None:
            return self.fail(self._early or failure_from(RuntimeError("no job")))
        status = self._job.poll()
        if status is JobStatus.RUNNING:
            self.feedback_message = f"{self._job.name}: running"
            return Status.RUNNING
        job, self._job = self._job, None
        if status is not JobStatus.SUCCEEDED:
            return self.fail(job.failure or failure_from(RuntimeError(f"{job.name} {status.value}")))
        try:
            problem = self.finish(job.result())
        except Exception as e:  # noqa: BLE001
            problem = failure_from(e)
        if problem is not None:
            return self.fail(problem)
        self.feedback_message = f"{job.name}: done"
        return Status.SUCCESS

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
            problem = self.check()
        except Exception as e:  # noqa: BLE001
            problem = failure_from(e)
        return Status.SUCCESS if problem is None else self.fail(problem)
