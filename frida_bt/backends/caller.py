"""Which node is calling a backend right now: lets a failure script pick the calls of one node.

A leaf sets its caller (its stable path and its behaviour name) around the
code that calls its backends (starting and polling its Job, checking its
condition); :class:`frida_bt.backends.fake.script.Script` reads it to apply an
entry such as ``lift=fail:COLLISION`` or ``take/lift=hang`` to that node's
calls only.
"""

from __future__ import annotations

from contextvars import ContextVar
from dataclasses import dataclass


@dataclass(frozen=True)
class Caller:
    """The node making backend calls: its path from the tree's root and its behaviour name."""

    path: str
    leaf: str

    def matches(self, selector: str) -> int:
        """How specific ``selector`` is for this node (segments matched), 0 when it does not name it."""
        segments = selector.split("/")
        if self.path.split("/")[-len(segments):] == segments:
            return len(segments)
        return 1 if len(segments) == 1 and selector == self.leaf else 0


_CALLER: ContextVar[Caller | None] = ContextVar("frida_bt_caller", default=None)


def current() -> Caller | None:
    """The node calling now, or None (a call outside any leaf)."""
    return _CALLER.get()


class calling:  # noqa: N801 - used as a function: ``with calling(caller):``
    """Attribute the backend calls made inside to ``caller``.

    A class, not a ``contextlib.contextmanager``: every leaf enters it on every tick, and a
    generator-based context manager costs a few times more.
    """

    __slots__ = ("_caller", "_token")

    def __init__(self, caller: Caller | None) -> None:
        self._caller = caller

    def __enter__(self) -> None:
        self._token = _CALLER.set(self._caller)

    def __exit__(self, *exc: object) -> None:
        _CALLER.reset(self._token)
