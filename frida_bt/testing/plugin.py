"""pytest plugin: golden renders and golden tick-by-tick traces of tree files.

Registered through the ``pytest11`` entry point ``frida_bt``, so any project
that installs frida-bt can write::

    def test_pick_render(tree_render_snapshot):
        tree_render_snapshot("trees/pick.yaml", fmt="mermaid")

    def test_pick_trace(tree_trace_snapshot):
        run = tree_trace_snapshot("trees/pick.yaml", {"object": "bottle"}, inject="detect=miss", name="no_object")
        assert run.status == "FAILURE" and run.ticked("on_failure")

Goldens live in ``__goldens__/`` beside the test file; ``pytest
--update-goldens`` writes or rewrites them.  A relative tree path is resolved
from the test file's directory (not the working directory), so ``pytest
my_robot/tests`` passes from any folder; ``frida:pick.yaml`` names a packaged
tree.  Both fixtures take ``search_path=[...]`` for includes, also relative to
the test file.  Traces are recorded without wall times, so they are
deterministic for a given tree, params, seed and backend.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from frida_bt.testing.goldens import GOLDEN_DIR, UPDATE_FLAG, Goldens, trace_text


def pytest_addoption(parser: pytest.Parser) -> None:
    """Add ``--update-goldens``."""
    group = parser.getgroup("frida_bt")
    group.addoption(UPDATE_FLAG, action="store_true", default=False,
                    help="write or rewrite frida_bt golden files instead of comparing with them")


@pytest.fixture
def goldens(request: pytest.FixtureRequest) -> Goldens:
    """The golden files beside the requesting test (``<test dir>/__goldens__``)."""
    return Goldens(Path(request.path).parent / GOLDEN_DIR, update=request.config.getoption(UPDATE_FLAG))


def _stem(path: str | Path) -> str:
    return Path(str(path).rsplit(":", 1)[-1]).stem


def _from_test(request: pytest.FixtureRequest, path: str | Path) -> Path:
    """Return ``path`` relative to the requesting test file's directory (a ``frida:`` name as it is)."""
    from frida_bt.trees.paths import is_packaged

    if is_packaged(path) or Path(path).is_absolute():
        return Path(path)
    return Path(request.path).parent / path


@pytest.fixture
def tree_path(request: pytest.FixtureRequest) -> Callable[[str | Path], Path]:
    """``tree_path('../trees/tidy.yaml')``: a tree path resolved from the test file's directory."""
    return lambda path: _from_test(request, path)


@pytest.fixture
def tree_render_snapshot(goldens: Goldens, request: pytest.FixtureRequest) -> Callable[..., str]:
    """``check(path, fmt='unicode', name=None, search_path=())``: render a tree file and compare with its golden.

    The golden is ``__goldens__/<tree stem>.<fmt>.txt`` unless ``name`` is given.  Returns the render.
    """
    def check(path: str | Path, fmt: str = "unicode", name: str | None = None,
              search_path: tuple[str | Path, ...] = ()) -> str:
        from frida_bt.trees.render import render

        drawn = render(_from_test(request, path), fmt, search_path=[_from_test(request, d) for d in search_path])
        if isinstance(drawn, bytes):
            raise ValueError(f"format '{fmt}' is binary; snapshot a text format (unicode, ascii, dot, mermaid)")
        goldens.check(name or f"{_stem(path)}.{fmt}.txt", drawn)
        return drawn

    return check


@dataclass(frozen=True)
class SnapshotRun:
    """A traced run: its result and its trace records."""

    result: Any
    records: list[dict[str, Any]]

    @property
    def status(self) -> str:
        """'SUCCESS' or 'FAILURE'."""
        return str(self.result.status)

    def ticked(self, path: str) -> bool:
        """Whether the node at ``path`` (or whose path ends with '/' + ``path``) ever changed status."""
        for rec in self.records:
            for p in rec.get("status", {}) if rec.get("kind") == "tick" else ():
                if p == path or p.endswith("/" + path):
                    return True
        return False


@pytest.fixture
def tree_trace_snapshot(goldens: Goldens, request: pytest.FixtureRequest) -> Callable[..., SnapshotRun]:
    """``check(path, params=None, backend='fake', inject=None, seed=0, name=None, **run_kwargs)``.

    Runs the tree, records its trace without timings and compares it with
    ``__goldens__/<tree stem>[.<name>].trace.txt``.  ``backend`` is a bundle
    name or ready setup kwargs (e.g. fakes a previous run already used);
    ``run_kwargs`` go to :func:`frida_bt.runtime.run` (``inputs=``, ...).
    Returns a :class:`SnapshotRun` (``.result``, ``.records``, ``.ticked(path)``).
    """
    def check(path: str | Path, params: Mapping[str, Any] | None = None, backend: str | Mapping[str, Any] = "fake",
              inject: str | None = None, seed: int = 0, name: str | None = None, **run_kwargs: Any) -> SnapshotRun:
        from frida_bt.runtime import run
        from frida_bt.trace import Trace

        trace = Trace(timings=False)
        search = [_from_test(request, d) for d in run_kwargs.pop("search_path", ())]
        result = run(_from_test(request, path), dict(params or {}), backends=backend, inject=inject, seed=seed,
                     trace=trace, search_path=search, **run_kwargs)
        label = f"{_stem(path)}.{name}" if name else _stem(path)
        goldens.check(f"{label}.trace.txt", trace_text(trace.records))
        return SnapshotRun(result, trace.records)

    return check
