"""Where a tree bench's runs go: this process, a pool of local processes, or a Ray cluster.

Every way runs the same function on the same jobs and returns the results in job order, so
a bench's JSON and its ``--runs-out`` lines do not depend on where its runs went.
``--ray`` with no address starts a Ray of its own on this machine (``--workers`` CPUs, on
loopback) and shuts it down, with every process it started, when the runs are done; with
an address (``HOST:PORT``, ``ray://HOST:PORT`` or ``auto``) it joins that cluster and only
disconnects from it.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from frida_bt.errors import UsageError

LOCAL_RAY = "local"
"""``--ray``'s value when no address follows it: start a Ray on this machine."""
INSTALL_RAY = "pip install 'frida-bt[cluster]'"
LOOPBACK_ONLY_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
"""Ray reads this at import: '0' makes its node address the loopback one, so that the servers
of a Ray started here listen on 127.0.0.1 alone (``_node_ip_address`` by itself is replaced by
the machine's routable address, and the servers listen on every interface)."""

REACH_TIMEOUT_S = 5.0
"""Seconds to wait for a cluster's HOST:PORT to accept a connection before refusing it."""

Job = tuple[Any, ...]


def add_arguments(parser: Any) -> None:
    """The ``--ray [ADDRESS]`` flag of ``frida-bt bench TREE``."""
    parser.add_argument("--ray", nargs="?", const=LOCAL_RAY, default=None, metavar="ADDRESS",
                        type=lambda text: text or LOCAL_RAY,  # `--ray=` (an empty $ADDR): a Ray of its own
                        help="run the scenes on Ray: a Ray of its own on this machine (--workers CPUs) "
                             "without ADDRESS, else the cluster at ADDRESS (HOST:PORT, ray://HOST:PORT, auto); "
                             f"needs {INSTALL_RAY}")


def check_address(address: str | None) -> None:
    """Refuse a ``--ray`` value that is a tree param (``--ray object=bottle`` took the param)."""
    if address is not None and address != LOCAL_RAY and "=" in address and "://" not in address:
        raise UsageError(f"--ray {address}: that is a tree param, not a Ray address; "
                         "give the params before --ray, or the address as --ray=HOST:PORT")


def portable(path: str | Path | None) -> str | None:
    """Return an existing file's absolute path (a Ray worker's directory is not the bench's); else as given.

    A tree file is read where the run goes: on a cluster of several machines, at this same path."""
    if path is None:
        return None
    return str(Path(path).resolve()) if Path(path).is_file() else str(path)


def scene_for_workers(scene: str | Path | None) -> str | dict[str, Any] | None:
    """Return a scene as a run in another process or on another machine can read it: a packaged name
    as it is, a scene file as its checked spec (paths inside made absolute), so that neither the
    file nor a bench's temporary scene folder has to exist where the run goes."""
    if scene is None or not Path(scene).is_file():
        return None if scene is None else str(scene)
    from frida_bt.backends.sim.scenes import load_spec

    return load_spec(Path(scene))


@contextmanager
def scene_file(scene: str | dict[str, Any] | None) -> Iterator[str | None]:
    """Yield a scene a run can be given: a name or path as it is, a spec (``scene_for_workers``)
    written to a file of its own for the run's length (a run's trace names its scene file)."""
    if not isinstance(scene, dict):
        yield scene
        return
    import tempfile

    import yaml

    with tempfile.TemporaryDirectory(prefix="frida_bt_scene_") as tmp:
        path = Path(tmp) / f"{scene.get('name', 'scene')}.yaml"
        path.write_text(yaml.safe_dump(scene, sort_keys=False))
        yield str(path)


def run_jobs(fn: Callable[..., Any], jobs: Sequence[Job], *, workers: int, ray: str | None,
             advance: Callable[[], None]) -> list[Any]:
    """Return ``[fn(*job) for job in jobs]``, run here, in ``workers`` processes or on Ray.

    ``advance`` is called once per finished job, in the order they finish.

    Raises:
        UsageError: ``ray`` is given but Ray is not installed, or its cluster cannot be reached.
    """
    if ray is not None:
        return _on_ray(fn, jobs, ray, workers, advance)
    if workers <= 1:
        out = []
        for job in jobs:
            out.append(fn(*job))
            advance()
        return out
    results: list[Any] = [None] * len(jobs)
    # forkserver, not fork: a process with threads (a compute worker, an rclpy spin, a host's own)
    # forked mid-lock deadlocks the child -- a sim bench started from pytest hung so for 20 minutes
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("forkserver")) as pool:
        futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            advance()
    return results


def _import_ray(address: str) -> Any:
    if address == LOCAL_RAY:
        os.environ.setdefault(LOOPBACK_ONLY_ENV, "0")
    try:
        import ray
    except ImportError:
        raise UsageError(f"--ray: Ray is not installed; install it with: {INSTALL_RAY}") from None
    return ray


def _on_ray(fn: Callable[..., Any], jobs: Sequence[Job], address: str, workers: int,
            advance: Callable[[], None]) -> list[Any]:
    ray = _import_ray(address)
    owned = not ray.is_initialized()  # an embedding host that set Ray up keeps its own connection
    if owned:
        _connect(ray, address, workers)
    try:
        remote = ray.remote(fn)
        refs = [remote.remote(*job) for job in jobs]
        index = {ref: i for i, ref in enumerate(refs)}
        results: list[Any] = [None] * len(jobs)
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                results[index[ref]] = ray.get(ref)
                advance()
        return results
    finally:
        if owned:
            ray.shutdown()  # a Ray started here stops with every process it started; a cluster only loses us


def _check_reachable(address: str) -> None:
    """Refuse a HOST:PORT nothing listens on at once: Ray itself waits minutes for it."""
    import socket

    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit() or "://" in address:
        return  # 'auto' or ray://HOST:PORT: Ray finds or reports it
    try:
        socket.create_connection((host, int(port)), timeout=REACH_TIMEOUT_S).close()
    except OSError as e:
        raise UsageError(f"--ray {address}: no Ray cluster answers there ({e.strerror or e}); "
                         "start one with `ray start --head`, or give no address for a Ray of the bench's own") from None


def _connect(ray: Any, address: str, workers: int) -> None:
    import logging

    common = {"log_to_driver": False, "logging_level": logging.WARNING}
    try:
        if address == LOCAL_RAY:
            ray.init(_node_ip_address="127.0.0.1", num_cpus=max(1, workers), include_dashboard=False, **common)
        else:
            _check_reachable(address)
            ray.init(address=address, **common)
    except ConnectionError as e:
        raise UsageError(f"--ray {address}: cannot reach a Ray cluster there ({e}); "
                         "start one with `ray start --head`, or give no address for a Ray of the bench's own") from None
