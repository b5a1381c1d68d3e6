"""Blackboard access from a behaviour's declared ports.

A behaviour never names a raw key: it reads and writes *ports*; the tree
file decides which key each port is wired to, and this module resolves that
under the run's namespace and checks value types on write.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable, Mapping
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


def _run_client(owner: str, namespace: str) -> py_trees.blackboard.Client:
    """A py_trees client of the run under ``namespace``, kept so that :func:`release` takes it back."""
    client = py_trees.blackboard.Client(name=owner)
    _CLIENTS.setdefault(namespace.rstrip("/"), weakref.WeakSet()).add(client)
    return client


_ABSENT = object()
_BOARD = py_trees.blackboard.Blackboard


def _lookup(client: py_trees.blackboard.Client, full: str) -> object:
    """The value under the registered key ``full``, or ``_ABSENT`` when it holds none.

    Straight from py_trees' storage: a client's get() costs a few microseconds (name checks,
    access checks, remapping) and a leaf reads on every tick.  Through the client when py_trees'
    activity stream is on (a trace, a blackboard view), so that it logs the read, and for a
    nested name ('a.b', an attribute of a key's value).
    """
    if _BOARD.activity_stream is None and "." not in full:
        return _BOARD.storage.get(full, _ABSENT)
    return client.get(full) if client.exists(full) else _ABSENT


class RunKeys:
    """Whole-key reads and writes of a tree's own nodes (its root, a ``switch``) in one run's namespace.

    Through a py_trees client like a leaf's ports, not ``Blackboard.storage``: the keys are
    registered, show in py_trees' blackboard views, and go with the run's :func:`release`.
    """

    def __init__(self, owner: str, namespace: str, names: Iterable[str]) -> None:
        """Register write (and so read) access to each relative key in ``names``."""
        self._client = _run_client(owner, namespace)
        self._full = {name: absolute(namespace, name) for name in names}
        for full in self._full.values():
            self._client.register_key(key=full, access=py_trees.common.Access.WRITE)

    def exists(self, name: str) -> bool:
        """Return whether key ``name`` holds a value."""
        return _lookup(self._client, self._full[name]) is not _ABSENT

    def find(self, name: str) -> object | None:
        """Return the value of key ``name``, or None when it has none."""
        value = _lookup(self._client, self._full[name])
        return None if value is _ABSENT else value

    def set(self, name: str, value: object) -> None:
        """Write ``value`` to key ``name``."""
        self._client.set(self._full[name], value, overwrite=True)

    def unset(self, name: str) -> None:
        """Remove key ``name``'s value (nothing when it has none)."""
        self._client.unset(self._full[name])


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
        self._client = _run_client(owner, namespace)
        self._reads = {port: (absolute(namespace, name), key) for port, (name, key) in reads.items()}
        self._writes = {port: (absolute(namespace, name), key) for port, (name, key) in writes.items()}
        for full, _ in self._reads.values():
            self._client.register_key(key=full, access=py_trees.common.Access.READ)
        for full, _ in self._writes.values():
            self._client.register_key(key=full, access=py_trees.common.Access.WRITE)

    def has(self, port: str) -> bool:
        """Return whether the input port's key holds a value."""
        return _lookup(self._client, self._reads[port][0]) is not _ABSENT

    def get(self, port: str) -> object:
        """Return the value wired to input ``port``; MissingInput when absent."""
        full = self._reads[port][0]
        value = _lookup(self._client, full)
        if value is _ABSENT:
            raise MissingInput(f"input '{port}' reads '{full}', which nothing has written")
        return value

    def current(self, port: str) -> object | None:
        """Return what the key of port ``port`` (input or output) holds now, or None when nothing."""
        value = _lookup(self._client, self.key_of(port))
        return None if value is _ABSENT else value

    def set(self, port: str, value: object) -> None:
        """Write ``value`` to output ``port``; TypeError when it is not of the port's type."""
        full, key = self._writes[port]
        if not key.accepts(value):
            raise TypeError(f"output '{port}' ({full}) takes {key.type_name}, got {type(value).__name__}")
        self._client.set(full, value, overwrite=True)

    def key_of(self, port: str) -> str:
        """Return the absolute key a port is wired to."""
        return (self._reads.get(port) or self._writes[port])[0]
