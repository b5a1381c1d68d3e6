"""One generic registry of things by short name: behaviours, backends.

Registration is explicit (``@BEHAVIOURS.register("detect")``); third-party
packages add entries through an entry-point group, loaded on first lookup.
Unknown names fail with a guess and the list of known names.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterator
from importlib import metadata
from typing import Generic, TypeVar

T = TypeVar("T")


def suggest(name: str, known: list[str] | tuple[str, ...] | set[str]) -> str:
    """Return "did you mean 'x'?" for the closest known name, or ''."""
    close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else ""


class Registry(Generic[T]):
    """Named entries of one kind, e.g. behaviour classes."""

    def __init__(self, kind: str, entry_point_group: str | None = None) -> None:
        self.kind = kind
        self._entries: dict[str, T] = {}
        self._group = entry_point_group
        self._loaded_entry_points = entry_point_group is None

    def register(self, name: str) -> Callable[[T], T]:
        """Decorate a class (or factory) to register it under ``name``."""

        def add(entry: T) -> T:
            self.add(name, entry)
            return entry

        return add

    def add(self, name: str, entry: T) -> None:
        """Register ``entry`` under ``name``; a second entry of the same name is an error."""
        if name in self._entries and self._entries[name] is not entry:
            raise ValueError(f"{self.kind} '{name}' is already registered")
        self._entries[name] = entry

    def get(self, name: str) -> T:
        """Return the entry named ``name``; KeyError with a hint when unknown."""
        self._load_entry_points()
        try:
            return self._entries[name]
        except KeyError:
            raise KeyError(self.unknown_message(name)) from None

    def unknown_message(self, name: str) -> str:
        """Return the message for an unknown name: a guess and the known names."""
        hint = suggest(name, list(self._entries))
        known = ", ".join(sorted(self._entries))
        return f"unknown {self.kind} '{name}'" + (f"; {hint}" if hint else "") + f" known: {known}"

    def __contains__(self, name: object) -> bool:
        self._load_entry_points()
        return name in self._entries

    def names(self) -> list[str]:
        """Return the registered names, sorted."""
        self._load_entry_points()
        return sorted(self._entries)

    def items(self) -> Iterator[tuple[str, T]]:
        """Yield (name, entry) pairs sorted by name."""
        for name in self.names():
            yield name, self._entries[name]

    def _load_entry_points(self) -> None:
        # Entry points load lazily so that importing frida_bt stays cheap and a
        # broken plugin only hurts the lookups that happen after it is found.
        if self._loaded_entry_points:
            return
        self._loaded_entry_points = True
        assert self._group is not None
        for ep in metadata.entry_points(group=self._group):
            ep.load()
