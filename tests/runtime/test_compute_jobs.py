"""ComputeJob: the function runs in the worker, polls only look, and physics is held while a result is out."""

from __future__ import annotations

import threading

from frida_bt.backends.base import JobStatus
from frida_bt.backends.jobs import ComputeJob, ComputeWorker, poll_settled
from frida_bt.errors import BackendError
from frida_bt.types import FailureKind


def test_the_function_runs_in_the_worker_and_its_value_comes_on_a_later_poll() -> None:
    worker = ComputeWorker()
    gate, ran_on = threading.Event(), []

    def fn() -> int:
        ran_on.append(threading.get_ident())
        gate.wait(10)
        return 42

    job = ComputeJob("answer", fn, worker=worker)
    assert job.poll() is JobStatus.RUNNING  # the starting poll returns at once, the function waits on the gate
    assert job.poll() is JobStatus.RUNNING and worker.busy() and worker.holding()
    gate.set()
    assert worker.wait(10)
    assert not worker.busy() and worker.holding()  # returned, but the tree has not seen the value yet
    assert job.poll() is JobStatus.SUCCEEDED and job.result() == 42
    assert not worker.holding()
    assert ran_on and ran_on[0] != threading.get_ident()


def test_even_a_quick_function_takes_two_polls() -> None:
    worker = ComputeWorker()
    job = ComputeJob("quick", lambda: 1, worker=worker)
    assert job.poll() is JobStatus.RUNNING  # never on the starting poll: tick counts must not depend on speed
    worker.wait()
    assert job.poll() is JobStatus.SUCCEEDED


def test_the_snapshot_is_taken_on_the_polling_thread_when_the_job_starts() -> None:
    worker, state = ComputeWorker(), {"q": 1}
    seen = []
    job = ComputeJob("snap", lambda q: seen.append((q, threading.get_ident())) or q,
                     snapshot=lambda: state["q"], worker=worker)
    job.poll()
    state["q"] = 2  # the tick thread moves on; the worker uses what was read at the start
    assert poll_settled(job, worker) is JobStatus.SUCCEEDED and job.result() == 1


def test_a_backend_error_becomes_the_failure() -> None:
    worker = ComputeWorker()

    def fn() -> None:
        raise BackendError(FailureKind.PERCEPTION, "NO_GRASP", "none")

    job = ComputeJob("fails", fn, worker=worker)
    assert poll_settled(job, worker) is JobStatus.FAILED
    assert job.failure.code == "NO_GRASP" and not worker.holding()


def test_cancel_drops_the_outcome_and_holds_physics_only_until_the_function_returns() -> None:
    worker, gate = ComputeWorker(), threading.Event()
    job = ComputeJob("slow", lambda: gate.wait(10), worker=worker)
    job.poll()
    job.cancel()
    assert job.poll() is JobStatus.CANCELED and worker.holding()  # the function still runs
    gate.set()
    worker.wait(10)
    assert not worker.holding()


def test_jobs_run_one_at_a_time_in_the_order_they_started() -> None:
    worker, order, lock = ComputeWorker(), [], threading.Lock()
    inside = {"n": 0, "max": 0}

    def work(i: int) -> int:
        with lock:
            inside["n"] += 1
            inside["max"] = max(inside["max"], inside["n"])
        order.append(i)
        with lock:
            inside["n"] -= 1
        return i

    jobs = [ComputeJob(f"j{i}", lambda i=i: work(i), worker=worker) for i in range(20)]
    for job in jobs:
        job.poll()
    worker.wait(10)
    assert [poll_settled(j, worker) for j in jobs] == [JobStatus.SUCCEEDED] * 20
    assert order == list(range(20)) and inside["max"] == 1
