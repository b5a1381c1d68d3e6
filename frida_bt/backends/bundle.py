"""The typed bundle of backends a tree runs on: :class:`Backends`.

A bundle factory (``sim``, ``fake``, ``ros2`` or a plugin's, see
:func:`frida_bt.backends.make_backends`) returns one; the runtime sets a tree
up with it and every leaf keeps it as ``self.backends``, so
``self.backends.motion`` is a :class:`~frida_bt.backends.base.Motion` to the
type checker as well as at run time.

py_trees hands backends to nodes as ``BehaviourTree.setup(**kwargs)``, so a
bundle is also a read-only mapping of what it provides (``tree.setup(**bundle)``,
``bundle["clock"]``); a leaf set up from plain keyword arguments (a host that
passes its own dict) builds its bundle with :meth:`Backends.of`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING, Any, Protocol

from frida_bt.backends.base import Gripper, Grasping, Motion, Perception, Placing, World
from frida_bt.clock import Clock
from frida_bt.errors import FridaError
from frida_bt.recording import NullRecorder, Recorder

if TYPE_CHECKING:
    import numpy as np

TASK_BACKENDS = ("perception", "grasping", "placing", "motion", "gripper")
"""The fields that hold the task Protocols (what leaves call, traces record and scripts inject into)."""


class BackendMissing(FridaError):
    """A backend that a leaf needs is not in its bundle."""


class FailureScript(Protocol):
    """A failure script the bundle's calls follow (``--inject``; :mod:`frida_bt.backends.fake.script`)."""

    def check_nodes(self, nodes: list[tuple[str, str]]) -> None:
        """Raise UsageError when an entry names a node that is not among ``nodes`` (path, leaf name)."""
        ...

    def unscripted(self) -> AbstractContextManager[None]:
        """Within this context calls use up no scripted outcome (the runtime reading the robot's state)."""
        ...


class Closeable(Protocol):
    """Something a bundle opened (a ROS node) that whoever built the bundle closes."""

    def close(self) -> None:
        """Release it; idempotent."""
        ...


class _Absent:
    """Stands in for a task backend a bundle does not provide; any use says which one is missing."""

    def __init__(self, name: str) -> None:
        self._name = name

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__"):  # copy, pickle and hasattr() probe these: not a use
            raise AttributeError(attr)
        raise BackendMissing(f"no '{self._name}' backend in this bundle (wanted its {attr})")

    def __repr__(self) -> str:
        return f"<no {self._name} backend>"


def _absent(name: str) -> Any:
    return dataclasses.field(default_factory=lambda: _Absent(name))


@dataclasses.dataclass(frozen=True, eq=False)
class Backends(Mapping[str, Any]):
    """The backends of one run: the task Protocols, the world (sim), the clock, rng and recorder.

    A task backend the bundle does not provide is absent: :meth:`has` is False, the mapping leaves
    it out, and a leaf that needs it fails in ``setup()``.
    """

    perception: Perception = _absent("perception")
    grasping: Grasping = _absent("grasping")
    placing: Placing = _absent("placing")
    motion: Motion = _absent("motion")
    gripper: Gripper = _absent("gripper")
    world: World | None = None
    """The simulated world (sim only): the runtime steps it and asks its oracle."""
    clock: Clock | None = None
    """The run's clock: the world's sim time on the sim, a SimClock on the fakes, ROS time on a robot
    (a fresh SimClock when :func:`frida_bt.backends.complete` finds none)."""
    rng: np.random.Generator | None = None
    """The bundle's seeded generator (filled from the seed by :func:`frida_bt.backends.make_backends`)."""
    recorder: Recorder = dataclasses.field(default_factory=NullRecorder)
    """Where the run's recording goes; given when the bundle is built."""
    script: FailureScript | None = None
    """The failure script the bundle's calls follow (fakes, ``--inject``); the runtime checks its node names."""
    owned: tuple[Closeable, ...] = ()
    """What the bundle opened besides the world; :meth:`close` closes it."""
    extra: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """Anything else a bundle (a plugin's) hands its own leaves, by setup-kwarg name."""

    @classmethod
    def of(cls, kwargs: Mapping[str, Any]) -> Backends:
        """Return a bundle of setup kwargs (a dict of Protocol implementations); unknown names go to ``extra``."""
        if isinstance(kwargs, Backends):
            return kwargs
        names = _FIELDS - {"extra"}
        given = {k: v for k, v in kwargs.items() if k in names and v is not None}
        extra = {**dict(kwargs.get("extra") or {}), **{k: v for k, v in kwargs.items() if k not in _FIELDS}}
        return cls(**given, extra=extra)

    def has(self, name: str) -> bool:
        """Whether the bundle provides ``name`` (a field or an extra)."""
        return name in self._provided()

    def replace(self, **changes: Any) -> Backends:
        """Return a copy with ``changes`` (field names; ``None`` drops a task backend)."""
        for name in TASK_BACKENDS:
            if name in changes and changes[name] is None:
                changes[name] = _Absent(name)
        return dataclasses.replace(self, **changes)

    def close(self) -> None:
        """Close what the bundle opened: the world's physics client, then ``owned`` (a ROS node)."""
        if self.world is not None:
            self.world.close()
        for thing in self.owned:
            thing.close()

    def _provided(self) -> dict[str, Any]:
        out = {f: v for f in _SETUP_FIELDS if (v := getattr(self, f)) is not None and not isinstance(v, _Absent)}
        out.update(self.extra)
        return out

    # Mapping: the setup kwargs view (``tree.setup(**bundle)``, ``bundle["clock"]``).
    def __getitem__(self, name: str) -> Any:
        return self._provided()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._provided())

    def __len__(self) -> int:
        return len(self._provided())


_FIELDS = frozenset(f.name for f in dataclasses.fields(Backends))
_SETUP_FIELDS = tuple(f.name for f in dataclasses.fields(Backends) if f.name not in ("owned", "extra"))


@dataclasses.dataclass(frozen=True)
class BackendOptions:
    """What a bundle factory builds from: the one options object of ``make_backends`` and the bundles."""

    seed: int = 0
    """Seeds the bundle's ``rng`` (and, on the sim, the scene's layout when ``scene`` gives none)."""
    scene: str | None = None
    """A sim scene name or scene YAML file (sim only)."""
    gui: bool = False
    """Open the physics window (sim only)."""
    inject: str | None = None
    """A failure script in the fake script grammar (docs/testing.md)."""
    recorder: Recorder | None = None
    """The run's recorder; the bundle's ``recorder`` (a NullRecorder when None)."""
    extra: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """Bundle-specific options (the sim's SimConfig fields, the ros2 bundle's ``wait``, ...)."""

    @classmethod
    def of(cls, options: BackendOptions | None = None, /, **fields: Any) -> BackendOptions:
        """Return ``options`` (default all defaults) with ``fields``; names it has no field for go to ``extra``."""
        base = options or cls()
        own = {k: v for k, v in fields.items() if k in _OPTION_FIELDS and k != "extra"}
        extra = {**base.extra, **dict(fields.get("extra") or {}),
                 **{k: v for k, v in fields.items() if k not in _OPTION_FIELDS}}
        return dataclasses.replace(base, **own, extra=extra)


_OPTION_FIELDS = frozenset(f.name for f in dataclasses.fields(BackendOptions))

__all__ = ["TASK_BACKENDS", "BackendMissing", "BackendOptions", "Backends", "Closeable", "FailureScript"]
