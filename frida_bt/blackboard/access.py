"""Blackboard access from a behaviour's declared ports.

A behaviour never names a raw key: it reads and writes *ports*; the tree
file decides which key each port is wired to, and this module resolves that
under the run's namespace and checks value types on write.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from typing import Any

import py_trees

from frida_bt.blackboard.keys import Key


class MissingInput(LookupError):
    """A required input port's key has not been written yet."""


def absolute(namespace: str, key: str) -> str:
    """Return ``key`` under ``namespace`` ('/frida/pick_1' + 'grasps')."""
    return f"{namespace.rstrip('/')}/{key}"


_CLIENTS: dict[str, weakref.WeakSet[py_trees.blackboard.Client]] = {}
"""The py_trees clients made for each run namespace, so a run can take them back (:func:`release`)."""


def release(namespace: str) -> None:
    """Remove a finished run's keys and clients from py_trees' process-global blackboard.

    py_trees keeps every client and key for the life of the process; without this each run of a
    loaded tree left its namespace behind (7 keys and 151 clients per fake pick).
    """
    prefix = namespace.rstrip("/") + "/"
    store = py_trees.blackboard.Blackboard
    # Not Client.unregister(): it raises KeyError for a key one client both reads and writes.
    ids = {c.unique_identifier for c in _CLIENTS.pop(namespace.rstrip("/"), ())}
    for uid in ids:
        store.clients.pop(uid, None)
    for key in [k for k in store.storage if k.startswith(prefix)]:
        store.unset(key)
    for key in list(store.metadata):
        if key.startswith(prefix):
            del store.metadata[key]
        elif ids:  # a client of the run that also used a key outside it (none do today)
            meta = store.metadata[key]
            meta.read -= ids
            meta.write -= ids
            meta.exclusive -= ids


class PortAccess:
    """Typed reads and writes of one behaviour's ports."""

    def __init__(
        self,
        owner: str,
        namespace: str,
        reads: Mapping[str, tuple[str, Key[Any]]],
        writes: Mapping[str, tuple[str, Key[Any]]],
    ) -> None:
        """Register the keys; ``reads``/``writes`` map port -> (relative key name, declared Key)."""
        self._client = py_trees.blackboard.Client(name=owner)
        _CLIENTS.setdefault(namespace.rstrip("/"), weakref.WeakSet()).add(self._client)
        self._reads = {port: (absolute(namespace, name), key) for port, (name, key) in reads.items()}
        self._writes = {port: (absolute(namespace, name), key) for port, (name, key) in writes.items()}
        for full, _ in self._reads.values():
            self._client.register_key(key=full, access=py_trees.common.Access.READ)
        for full, _ in self._writes.values():
            self._client.register_key(key=full, access=py_trees.common.Access.WRITE)

    def has(self, port: str) -> bool:
        """Return whether the input port's key holds a value."""
        return self._client.exists(self._reads[port][0])

    def get(self, port: str) -> object:
        """Return the value wired to input ``port``; MissingInput when absent."""
        full, _ = self._reads[port]
        if not self._client.exists(full):
            raise MissingInput(f"input '{port}' reads '{full}', which nothing has written")
        return self._client.get(full)

    def set(self, port: str, value: object) -> None:
        """Write ``value`` to output ``port``; TypeError when it is not of the port's type."""
        full, key = self._writes[port]
        if not key.accepts(value):
            raise TypeError(f"output '{port}' ({full}) takes {key.type_name}, got {type(value).__name__}")
        self._client.set(full, value, overwrite=True)

    def key_of(self, port: str) -> str:
        """Return the absolute key a port is wired to."""
        return (self._reads.get(port) or self._writes[port])[0]
