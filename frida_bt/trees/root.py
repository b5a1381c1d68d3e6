"""The root of a loaded tree: one run's namespace, inputs, outputs and failure.

:class:`TreeRoot` is a py_trees decorator around the built tree, so a host
application can add it to its own tree like any other subtree.  Each time it
starts it clears the run's ``last_failure`` and checks that the declared
``inputs`` were provided (a missing one fails the run with MISSING_INPUT
before any leaf runs).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import py_trees
from py_trees.common import Status

from frida_bt.blackboard.access import RunKeys, absolute
from frida_bt.blackboard.keys import LAST_FAILURE, Key
from frida_bt.errors import UsageError
from frida_bt.trees.spec import TreeSpec
from frida_bt.types import Code, Failure, FailureKind


class TreeRoot(py_trees.decorators.Decorator):
    """A loaded tree: its spec, its run namespace and its result."""

    is_tree_root = True
    """Node paths (``Failure.node``, traces) start below this wrapper."""

    def __init__(self, child: py_trees.behaviour.Behaviour, spec: TreeSpec, namespace: str,
                 key_types: Mapping[str, Key[Any]] | None = None) -> None:
        """Wrap the built ``child`` of ``spec``; keys live under ``namespace``."""
        super().__init__(name=spec.name, child=child)
        self.spec = spec
        self.namespace = namespace
        self._types = dict(key_types or {})
        names = dict.fromkeys((LAST_FAILURE.name, *spec.input_keys, *spec.output_keys))
        self._keys = RunKeys(spec.name, namespace, names)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Start a run (clear last_failure, check inputs), then tick the tree.

        Written out rather than delegating to Decorator.tick: the root is on every tick's path,
        and one generator layer less (and no per-tick status-list check) keeps a loaded tree's
        tick as cheap as the same tree built by hand.
        """
        if self.status != Status.RUNNING and not self._start_run():
            self.stop(Status.FAILURE)
            yield self
            return
        yield from self.decorated.tick()
        status = self.decorated.status
        if status != Status.RUNNING:
            self.stop(status)
        self.status = status
        yield self

    def _start_run(self) -> bool:
        """Clear last_failure and check the declared inputs; False (with a failure recorded) if any is missing."""
        self._keys.unset(LAST_FAILURE.name)
        missing = [k for k in self.spec.input_keys if not self._keys.exists(k)]
        if missing:
            self._keys.set(LAST_FAILURE.name, Failure(
                FailureKind.PRECONDITION, Code.MISSING_INPUT,
                f"tree '{self.spec.name}' needs input(s) {', '.join(missing)}; use set_inputs()", self.name))
            self.feedback_message = f"missing input(s): {', '.join(missing)}"
            return False
        self.initialise()
        return True

    def update(self) -> Status:
        """Report the tree's status."""
        return self.decorated.status

    def set_inputs(self, mapping: Mapping[str, Any]) -> None:
        """Write the caller's values of declared ``inputs`` keys into this run's namespace."""
        for key, value in mapping.items():
            if key not in self.spec.input_keys:
                declared = ", ".join(self.spec.input_keys) or "none"
                raise UsageError(f"tree '{self.spec.name}' has no input '{key}' (declared inputs: {declared})")
            declared_type = self._types.get(key)
            if declared_type is not None and not declared_type.accepts(value):
                raise UsageError(f"input '{key}' of tree '{self.spec.name}' takes {declared_type.type_name}, "
                                 f"got {type(value).__name__}")
            self._keys.set(key, value)

    def outputs(self) -> dict[str, Any]:
        """Return the declared ``outputs`` keys that hold a value, by key name."""
        out = {}
        for key in self.spec.output_keys:
            if self._keys.exists(key):
                out[key] = self._keys.find(key)
        return out

    def last_failure(self) -> Failure | None:
        """Return why this tree failed: the most recent failure recorded in its run; None after a SUCCESS.

        While the tree runs it is the latest failure so far (a candidate that failed and was
        recovered from); once it has succeeded, the failures it recovered from are not an answer.
        """
        if self.status == Status.SUCCESS:
            return None
        value = self._keys.find(LAST_FAILURE.name)
        return value if isinstance(value, Failure) else None

    def key(self, name: str) -> str:
        """Return the absolute blackboard key of ``name`` in this run."""
        return absolute(self.namespace, name)
