"""Backends: the Protocols in ``base`` and their implementations (sim, fake, ros2).

:func:`make_backends` is the one place that names a concrete backend: it turns
a short name and a :class:`BackendOptions` into a typed :class:`Backends`
bundle (``perception``, ``grasping``, ``placing``, ``motion``, ``gripper``,
optionally ``world``, plus ``clock``, ``rng`` and ``recorder``), which sets a
tree up (``BehaviourTree.setup(**bundle)``).
Each implementation is imported only when asked for, so ``import frida_bt``
and ``frida-bt validate`` never load pybullet, open3d or pinocchio.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
from collections.abc import Callable, Mapping
from typing import Any

from frida_bt.backends.bundle import BackendOptions, Backends
from frida_bt.errors import UsageError
from frida_bt.recording import Recorder
from frida_bt.registry import Registry, suggest

BackendFactory = Callable[[BackendOptions], "Backends | Mapping[str, Any]"]

BACKENDS: Registry[BackendFactory] = Registry("backend", entry_point_group="frida_bt.backends")
"""Backend bundles by name; a factory takes a :class:`BackendOptions` and returns a :class:`Backends`
(or a mapping of setup kwargs, which :meth:`Backends.of` turns into one)."""

SIM_BUNDLE = "frida_bt.backends.sim.bundle"
FAKE_MODULE = "frida_bt.backends.fake"
ROS2_BUNDLE = "frida_bt.backends.ros2.bundle"


class BackendUnavailable(UsageError):
    """A known backend that cannot be built here (its module or its libraries are missing)."""


def _import(module: str, backend: str) -> Any:
    """Import a backend's module, turning 'not written yet' or 'not installed' into a clear error."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as e:
        missing = e.name or "?"
        if module.startswith(missing) or missing.startswith(module):
            raise BackendUnavailable(f"backend '{backend}' is not available: module {module} does not exist yet") from e
        raise BackendUnavailable(
            f"backend '{backend}' needs the Python package '{missing}', which is not installed;"
            " install the project with its extras: pip install -e '.[all]'"
        ) from e


@BACKENDS.register("fake")
def _fake(options: BackendOptions) -> Backends:
    """Deterministic fakes; ``inject`` is a script of failures to inject (see backends/fake.py)."""
    if options.extra:
        raise UsageError(f"backend 'fake' takes no options, got: {', '.join(sorted(options.extra))}")
    if options.scene is not None:
        raise UsageError("backend 'fake' has no scenes; drop --scene or use --backend sim")
    fake = _import(FAKE_MODULE, "fake")
    return Backends.of(fake.make_fake_backends(options.inject or "", options.seed))


@BACKENDS.register("sim")
def _sim(options: BackendOptions) -> Backends:
    """The pybullet simulation with open3d perception and pinocchio/OMPL/ruckig motion."""
    from frida_bt.backends import inject as injection

    # bad specs fail before pybullet starts
    script = injection.script_for_real_backends(options.inject) if options.inject else None
    if options.scene is not None:
        from frida_bt.backends.sim.scenes import load_spec

        load_spec(options.scene)  # so does a bad scene, with every problem located
    bundle = _import(SIM_BUNDLE, "sim")
    built = Backends.of(bundle.make_sim_backends(dataclasses.replace(options, inject=None)))
    return injection.inject(built, script) if script is not None else built


@BACKENDS.register("ros2")
def _ros2(options: BackendOptions) -> Backends:
    """FRIDA's nodes over ROS 2 (FRIDA's stack, or ``frida-bt serve sim``); options in backends/ros2/bundle.py."""
    if options.scene is not None or options.gui or options.inject:
        flag = "--scene" if options.scene is not None else "--gui" if options.gui else "--inject"
        raise UsageError(f"backend 'ros2' drives the robot's (or a server's) world: {flag} does not apply;"
                         " give the scene to the server (frida-bt serve sim --scene NAME)")
    bundle = _import(ROS2_BUNDLE, "ros2")
    return Backends.of(bundle.make_ros2_backends(seed=options.seed, **options.extra))


def sim_available() -> bool:
    """Return whether the sim bundle module exists (without importing its heavy libraries)."""
    return importlib.util.find_spec(SIM_BUNDLE) is not None


def default_backend() -> str:
    """Return ``'sim'`` once the sim bundle exists, else ``'fake'``."""
    return "sim" if sim_available() else "fake"


def resolve_backend(name: str | None) -> tuple[str, str]:
    """Return (backend name, note): the default when ``name`` is None, with a note when it is not sim.

    Raises:
        UsageError: 'sim' was asked for but its bundle does not exist yet.
    """
    if name is None:
        chosen = default_backend()
        note = "" if chosen == "sim" else (
            f"note: the sim backend is not available yet (no module {SIM_BUNDLE}); using --backend {chosen}")
        return chosen, note
    if name == "sim" and not sim_available():
        raise BackendUnavailable(f"backend 'sim' is not available yet: module {SIM_BUNDLE} does not exist;"
                                 " use --backend fake")
    return name, ""


def make_backends(name: str, options: BackendOptions | None = None, /, **fields: Any) -> Backends:
    """Build backend bundle ``name``.

    Args:
        name: 'sim', 'fake', or a name a plugin registered in ``frida_bt.backends``.
        options: what to build it from (:class:`BackendOptions`: seed, scene, gui, inject, recorder
            and the bundle's own options in ``extra``).
        **fields: :class:`BackendOptions` fields by name, over ``options``; any other name is a
            bundle-specific option (``make_backends("ros2", seed=0, wait=10.0)``).

    Returns:
        The :class:`Backends`; always with a ``clock``, an ``rng`` and a ``recorder``.

    Raises:
        UsageError: an unknown name, a bad option, or a backend that cannot be built here.
    """
    if name not in BACKENDS:
        hint = suggest(name, BACKENDS.names())
        raise UsageError(f"unknown backend '{name}'" + (f"; {hint}" if hint else "")
                         + f" known: {', '.join(BACKENDS.names())}")
    opts = BackendOptions.of(options, **fields)
    return complete(Backends.of(BACKENDS.get(name)(opts)), seed=opts.seed, recorder=opts.recorder)


def complete(backends: Mapping[str, Any], *, seed: int, recorder: Recorder | None = None) -> Backends:
    """Return ``backends`` as a bundle with a ``clock`` (a SimClock when it has none), ``rng`` (from
    ``seed`` when it has none) and ``recorder`` (when given)."""
    import numpy as np

    from frida_bt.clock import SimClock

    bundle = Backends.of(backends)
    changes: dict[str, Any] = {}
    if bundle.clock is None:
        changes["clock"] = SimClock()
    if bundle.rng is None:
        changes["rng"] = np.random.default_rng(seed)
    if recorder is not None:
        changes["recorder"] = recorder
    return bundle.replace(**changes) if changes else bundle
