"""A bug in our own code is not a task failure: no recovery retries it; it raises, or ends the run INTERNAL_ERROR.

Backend faults (BackendError) stay typed failures that the tree recovers from.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from frida_bt import run
from frida_bt.backends.fake import make_fake_backends
from frida_bt.backends.jobs import ComputeJob
from frida_bt.errors import BackendError
from frida_bt.runtime import RAISE_BUGS_ENV
from frida_bt.types import Code, FailureKind

RETRIED_DETECT = """
tree: t
params: {}
root:
  sequence:
    name: t
    children:
      - retry:
          name: detect_retry
          attempts: 3
          child:
            detect: {label: bottle}
"""


class Buggy:
    """A perception backend whose detect goes wrong in one of three ways, counting its calls."""

    def __init__(self, inner: Any, how: str) -> None:
        self.inner, self.how, self.calls = inner, how, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def detect(self, label: str) -> Any:
        self.calls += 1
        if self.how == "raise_in_call":
            return {}["no such key"]
        if self.how == "raise_in_job":
            return ComputeJob("detect", lambda: {}["no such key"])
        raise BackendError(FailureKind.PERCEPTION, Code.OBJECT_NOT_FOUND, "a typed fault")


class StopLog:
    def __init__(self, inner: Any) -> None:
        self.inner, self.stopped = inner, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def stop(self) -> None:
        self.stopped += 1
        self.inner.stop()


def _backends(how: str) -> tuple[dict[str, Any], Buggy, StopLog]:
    kw = dict(make_fake_backends())
    kw["perception"] = buggy = Buggy(kw["perception"], how)
    kw["motion"] = motion = StopLog(kw["motion"])
    return kw, buggy, motion


@pytest.mark.parametrize("how", ["raise_in_call", "raise_in_job"])
def test_a_bug_raises_in_the_test_mode_after_the_safe_stop(how: str, tree_file: Callable[..., Path]) -> None:
    kw, buggy, motion = _backends(how)
    with pytest.raises(KeyError, match="no such key"):
        run(tree_file(RETRIED_DETECT), backends=kw)
    assert buggy.calls == 1 and motion.stopped == 1


@pytest.mark.parametrize("how", ["raise_in_call", "raise_in_job"])
def test_a_bug_ends_the_run_as_internal_error_without_a_retry(how: str, tree_file: Callable[..., Path],
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(RAISE_BUGS_ENV, "0")
    kw, buggy, motion = _backends(how)
    result = run(tree_file(RETRIED_DETECT), backends=kw)
    assert result.status == "FAILURE" and result.failure is not None
    assert (result.failure.kind, result.failure.code) == (FailureKind.EXECUTION, Code.INTERNAL_ERROR)
    assert result.failure.node == "t/detect_retry/detect"
    assert result.failure.message.startswith("KeyError: 'no such key' (test_bugs.py:")
    assert buggy.calls == 1, "a recovery branch retried a bug"
    assert motion.stopped == 1


def test_a_backend_fault_stays_a_typed_failure_that_recovery_retries(tree_file: Callable[..., Path]) -> None:
    kw, buggy, _ = _backends("typed")
    result = run(tree_file(RETRIED_DETECT), backends=kw)
    assert result.failure is not None and result.failure.code == Code.OBJECT_NOT_FOUND
    assert result.failure.node == "t/detect_retry/detect"
    assert buggy.calls == 3


def test_the_suite_runs_in_the_raising_mode() -> None:
    import os

    assert os.environ.get(RAISE_BUGS_ENV) == "1"
