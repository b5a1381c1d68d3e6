"""Helpers for leaf tests: build a leaf by name, seed the blackboard, tick on the fake clock."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import py_trees
import pytest
from py_trees.common import Status

import frida_bt.behaviours  # noqa: F401 - registers the leaves
from frida_bt.backends.base import JobStatus
from frida_bt.backends.fake import make_fake_backends
from frida_bt.backends.jobs import JobSpy
from frida_bt.behaviours.base import BEHAVIOURS, Leaf

NS = "/frida/test"
DT = 0.02


def leaf(name: str, node_name: str | None = None, wiring: dict[str, str] | None = None, **params: Any) -> Leaf:
    """Build the registered leaf ``name`` with ``params`` under the test namespace."""
    cls = BEHAVIOURS.get(name)
    return cls(node_name or name, cls.Params(**params), namespace=NS, wiring=wiring)


def put(key: str, value: Any) -> None:
    """Write ``value`` under the test namespace."""
    py_trees.blackboard.Blackboard.set(f"{NS}/{key}", value)


def get(key: str) -> Any:
    """Read a key under the test namespace (KeyError when absent)."""
    return py_trees.blackboard.Blackboard.get(f"{NS}/{key}")


def has(key: str) -> bool:
    """Return whether the key under the test namespace is set."""
    return py_trees.blackboard.Blackboard.exists(f"{NS}/{key}")


def tick_until_done(node: py_trees.behaviour.Behaviour, kw: dict[str, Any], max_ticks: int = 500) -> tuple[Status, int]:
    """Set up ``node`` with the fakes, tick it until it ends, advancing the clock DT per tick."""
    tree = py_trees.trees.BehaviourTree(node)
    tree.setup(**kw)
    for n in range(1, max_ticks + 1):
        tree.tick()
        if node.status in (Status.SUCCESS, Status.FAILURE):
            return node.status, n
        kw["clock"].advance(DT)
    return node.status, max_ticks


class CancelCounter(JobSpy):
    """Wraps a backend so that every Job it returns counts its cancels (kept in ``jobs``)."""

    def __init__(self, backend: Any) -> None:
        self.jobs: list[_CountingJob] = []
        super().__init__(backend, self.jobs, wrap=_CountingJob)


class _CountingJob:
    def __init__(self, job: Any) -> None:
        self._job, self.name, self.cancels = job, job.name, 0

    def poll(self) -> JobStatus:
        return self._job.poll()

    def result(self) -> Any:
        return self._job.result()

    @property
    def failure(self) -> Any:
        return self._job.failure

    def cancel(self) -> None:
        self.cancels += 1
        self._job.cancel()


@pytest.fixture
def kit() -> SimpleNamespace:
    """The helpers above, as one fixture (importlib mode cannot import conftest)."""
    return SimpleNamespace(leaf=leaf, put=put, get=get, has=has, tick=tick_until_done, CancelCounter=CancelCounter,
                           fakes=make_fake_backends, NS=NS, DT=DT)


def _value(job: Any) -> Any:
    assert job.poll() is JobStatus.SUCCEEDED, job.failure
    return job.result()


@pytest.fixture
def values() -> dict[str, Any]:
    """Plausible blackboard values, made by an all-ok fake world (keys as in blackboard/keys.py)."""
    from frida_bt.types import PickResult, Point, PlaceRequest

    kw = make_fake_backends()
    p, g, pl = kw["perception"], kw["grasping"], kw["placing"]
    target = _value(p.detect("bottle"))
    cluster = _value(p.pick_cloud("bottle", target.point))
    grasps = _value(g.grasps(cluster, "top", 5))
    plane = _value(p.place_cloud(PlaceRequest()))
    points = _value(pl.place_points(plane, PlaceRequest(), 3))
    bowl = _value(p.detect("bowl"))
    bowl_cluster = _value(p.pick_cloud("bowl", bowl.point))
    from frida_bt.behaviours import pour_geometry as pg

    plans = pg.pour_plans(grasps[0].pose, pg.cylinder_of(cluster), pg.cylinder_of(bowl_cluster), (0.0,),
                          clearance=0.04, lip_offset=0.0)
    return {
        "target": target, "cluster": cluster, "grasps": grasps, "grasp": grasps[0], "plane": plane,
        "place_points": points, "place_point": points[0], "flat_pose": _value(p.flat_grasp("fork", 10)),
        "bowl": bowl, "bowl_cluster": bowl_cluster, "pour_plans": plans, "pour_plan": plans[0],
        "pick_result": PickResult("bottle", grasps[0].pose, grasps[0].score, 0.18, 0.2),
        "ee_target": grasps[0].pose, "hand_point": Point((0.0, -0.5, 0.35)),
    }
