"""Properties over random failure scripts: trees always end with a recorded reason, and stopping
a running tree leaves no Job running."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import py_trees
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from py_trees.common import Status

from frida_bt.backends.base import JobStatus
from frida_bt.backends.fake import make_fake_backends
from frida_bt.backends.jobs import JobSpy
from frida_bt.trees import load_tree

TREES = Path(__file__).resolve().parents[2] / "trees"
CALLS = ("detect", "pick_cloud", "grasps", "move_joints", "move_to_pose", "close", "open", "attach",
         "place_cloud", "place_points", "flat_grasp", "guarded_descent")
OUTCOMES = st.sampled_from(["ok", "miss", "slip", "raise", "fail:PLAN_FAILED", "fail:COLLISION", "ok~0.04"])
SCRIPTS = st.dictionaries(st.sampled_from(CALLS), st.lists(OUTCOMES, min_size=1, max_size=4), max_size=5)
CASES = st.sampled_from([("pick.yaml", {"object": "bottle"}), ("pick.yaml", {"object": "fork"}),
                         ("pour.yaml", {"object": "cup", "hold": 0.1}),
                         ("manipulation.yaml", {"task_type": "pick_and_place", "object": "can"})])


def _setup(case, script):
    name, params = case
    kw = dict(make_fake_backends({"calls": script}))
    jobs: list[Any] = []
    for key in ("perception", "grasping", "placing", "motion", "gripper"):
        kw[key] = JobSpy(kw[key], jobs)
    root = load_tree(TREES / name, params)
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup(**kw)
    return kw, jobs, root, tree


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=CASES, script=SCRIPTS)
def test_a_tree_ends_with_a_reason_whatever_fails(case, script) -> None:
    py_trees.blackboard.Blackboard.clear()
    kw, _, root, tree = _setup(case, script)
    for _ in range(2000):
        tree.tick()  # never raises, whatever the backends do
        if root.status in (Status.SUCCESS, Status.FAILURE):
            break
        kw["clock"].advance(0.02)
    assert root.status in (Status.SUCCESS, Status.FAILURE)
    if root.status is Status.FAILURE:
        failure = root.last_failure()
        assert failure is not None and failure.code and failure.node


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=CASES, script=SCRIPTS, stop_after=st.integers(min_value=1, max_value=12))
def test_no_job_runs_after_the_tree_is_stopped(case, script, stop_after) -> None:
    py_trees.blackboard.Blackboard.clear()
    slow = {call: [o if "~" in o else f"{o}~0.06" for o in outcomes] for call, outcomes in script.items()}
    kw, jobs, root, tree = _setup(case, slow)
    for _ in range(stop_after):
        tree.tick()
        kw["clock"].advance(0.02)
    root.stop(Status.INVALID)
    # Read the status without polling: a poll would let a dropped (never canceled) job finish.
    running = [job.name for job in jobs if job._status is JobStatus.RUNNING]
    assert running == []
