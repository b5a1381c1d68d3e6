"""Backends: the Protocols in ``base`` and their implementations (sim, fake, ros2).

:func:`make_backends` is the one place that names a concrete backend: it turns
a short name into the keyword arguments ``BehaviourTree.setup(**kwargs)``
hands every leaf (``perception``, ``grasping``, ``placing``, ``motion``,
``gripper``, optionally ``world``, plus ``clock``, ``rng`` and ``recorder``).
Each implementation is imported only when asked for, so ``import frida_bt``
and ``frida-bt validate`` never load pybullet, open3d or pinocchio.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from typing import Any

from frida_bt.errors import UsageError
from frida_bt.registry import Registry, suggest

BackendFactory = Callable[..., dict[str, Any]]

BACKENDS: Registry[BackendFactory] = Registry("backend", entry_point_group="frida_bt.backends")
"""Backend bundles by name; a factory takes ``seed=, scene=, gui=, inject=`` and options."""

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
def _fake(*, seed: int, scene: str | None = None, gui: bool = False, inject: str | None = None,
          **options: Any) -> dict[str, Any]:
    """Deterministic fakes; ``inject`` is a script of failures to inject (see backends/fake.py)."""
    if options:
        raise UsageError(f"backend 'fake' takes no options, got: {', '.join(sorted(options))}")
    if scene is not None:
        raise UsageError("backend 'fake' has no scenes; drop --scene or use --backend sim")
    fake = _import(FAKE_MODULE, "fake")
    return dict(fake.make_fake_backends(inject or "", seed))


@BACKENDS.register("sim")
def _sim(*, seed: int, scene: str | None = None, gui: bool = False, inject: str | None = None,
         **options: Any) -> dict[str, Any]:
    """The pybullet simulation with open3d perception and pinocchio/OMPL/ruckig motion."""
    from frida_bt.backends import inject as injection

    script = injection.script_for_real_backends(inject) if inject else None  # bad specs fail before pybullet starts
    if scene is not None:
        from frida_bt.backends.sim.scenes import load_spec

        load_spec(scene)  # so does a bad scene, with every problem located
    bundle = _import(SIM_BUNDLE, "sim")
    kwargs = dict(bundle.make_sim_backends(seed=seed, scene=scene, gui=gui, **options))
    return {**injection.inject(kwargs, script), "script": script} if script is not None else kwargs


@BACKENDS.register("ros2")
def _ros2(*, seed: int, scene: str | None = None, gui: bool = False, inject: str | None = None,
          **options: Any) -> dict[str, Any]:
    """FRIDA's nodes over ROS 2 (FRIDA's stack, or ``frida-bt serve sim``); options in backends/ros2/bundle.py."""
    if scene is not None or gui or inject:
        flag = "--scene" if scene is not None else "--gui" if gui else "--inject"
        raise UsageError(f"backend 'ros2' drives the robot's (or a server's) world: {flag} does not apply;"
                         " give the scene to the server (frida-bt serve sim --scene NAME)")
    bundle = _import(ROS2_BUNDLE, "ros2")
    return dict(bundle.make_ros2_backends(seed=seed, **options))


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


def make_backends(name: str, *, seed: int, scene: str | None = None, gui: bool = False,
                  inject: str | None = None, **options: Any) -> dict[str, Any]:
    """Build the setup kwargs of backend bundle ``name``.

    Args:
        name: 'sim', 'fake', or a name a plugin registered in ``frida_bt.backends``.
        seed: seeds the bundle's ``rng`` (and, in sim, the scene when none is given).
        scene: a scene name or file (sim only).
        gui: open the physics GUI (sim only).
        inject: failure-injection script (the fake script grammar; on sim via backends.inject).
        **options: bundle-specific options.

    Returns:
        The kwargs for ``BehaviourTree.setup``; always with ``clock``, ``rng`` and ``recorder`` keys.

    Raises:
        UsageError: an unknown name, a bad option, or a backend that cannot be built here.
    """
    if name not in BACKENDS:
        hint = suggest(name, BACKENDS.names())
        raise UsageError(f"unknown backend '{name}'" + (f"; {hint}" if hint else "")
                         + f" known: {', '.join(BACKENDS.names())}")
    kwargs = BACKENDS.get(name)(seed=seed, scene=scene, gui=gui, inject=inject, **options)
    return complete(kwargs, seed=seed)


def complete(kwargs: dict[str, Any], *, seed: int) -> dict[str, Any]:
    """Fill in ``clock``, ``rng`` and ``recorder`` when a bundle did not provide them."""
    import numpy as np

    from frida_bt.clock import SimClock
    from frida_bt.recording import NullRecorder

    out = dict(kwargs)
    if out.get("clock") is None:
        out["clock"] = SimClock()
    if out.get("rng") is None:
        out["rng"] = np.random.default_rng(seed)
    if out.get("recorder") is None:
        out["recorder"] = NullRecorder()
    return out
