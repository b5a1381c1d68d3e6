"""Failure injection on real backends (``--inject`` with the sim)."""

from __future__ import annotations

import pytest

from frida_bt.backends.base import JobStatus
from frida_bt.backends.inject import inject, script_for_real_backends
from frida_bt.backends.jobs import done
from frida_bt.clock import SimClock
from frida_bt.errors import BackendError, UsageError
from frida_bt.types import Code, FailureKind


class CountingPerception:
    """A stand-in real backend: counts the calls that reach it."""

    def __init__(self) -> None:
        self.calls = 0

    def detect(self, label: str):  # noqa: ANN201 - a Job
        self.calls += 1
        return done("detect", label)


def _wrapped(spec: str, clock: SimClock | None = None) -> tuple[object, CountingPerception]:
    inner = CountingPerception()
    out = inject({"perception": inner, "clock": clock or SimClock()}, script_for_real_backends(spec))
    return out["perception"], inner


def test_scripted_misses_fail_before_the_backend_then_calls_go_through() -> None:
    perception, inner = _wrapped("detect=miss*2,ok")
    outcomes = []
    for _ in range(3):
        job = perception.detect("bottle")
        outcomes.append((job.poll(), job.failure.code if job.failure else job.result()))
    assert outcomes == [(JobStatus.FAILED, Code.OBJECT_NOT_FOUND), (JobStatus.FAILED, Code.OBJECT_NOT_FOUND),
                        (JobStatus.SUCCEEDED, "bottle")]
    assert inner.calls == 1
    assert perception.detect("x").failure is None  # the last outcome repeats: ok


def test_fail_code_keeps_its_kind_and_raise_raises() -> None:
    perception, _ = _wrapped("detect=fail:PLAN_FAILED,raise")
    job = perception.detect("bottle")
    assert job.poll() is JobStatus.FAILED and job.failure.kind is FailureKind.PLANNING
    with pytest.raises(BackendError, match="scripted exception"):
        perception.detect("bottle")


def test_hang_runs_until_canceled_and_latency_waits_on_the_clock() -> None:
    clock = SimClock()
    perception, inner = _wrapped("detect=hang,ok~0.5", clock)
    hung = perception.detect("bottle")
    assert hung.poll() is JobStatus.RUNNING
    hung.cancel()
    assert hung.poll() is JobStatus.CANCELED
    late = perception.detect("bottle")
    assert late.poll() is JobStatus.RUNNING and inner.calls == 0
    clock.advance(0.5)
    assert late.poll() is JobStatus.SUCCEEDED and late.result() == "bottle" and inner.calls == 1


@pytest.mark.parametrize("spec", ["close=slip", "detect=far", "state=hang", "state=far"])
def test_outcomes_that_need_the_fake_world_are_refused(spec: str) -> None:
    with pytest.raises(UsageError, match="fake backend only"):
        script_for_real_backends(spec)


@pytest.mark.sim
def test_sim_pick_retries_through_injected_detection_misses() -> None:
    from frida_bt import run

    recovered = run("trees/pick.yaml", {"object": "bottle"}, backends="sim", seed=0, inject="detect=miss*2,ok")
    assert recovered.status == "SUCCESS" and recovered.oracle["held"]
    exhausted = run("trees/pick.yaml", {"object": "bottle"}, backends="sim", seed=0, inject="detect=miss*3")
    assert exhausted.status == "FAILURE" and exhausted.failure.code == Code.OBJECT_NOT_FOUND
    assert not exhausted.oracle["held"]
