"""is_attached over ROS 2: the client's record of the attaches the server confirmed (no DDS: a stand-in caller).

FRIDA's scene services list no attached objects, so RosMotion.attached() is what this client
attached and the server answered success for, less what it detached or removed since.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest

pytest.importorskip("frida_interfaces.srv", reason="ROS 2 and the built frida_interfaces are not installed")

from frida_bt.backends.base import JobStatus  # noqa: E402
from frida_bt.backends.jobs import done, failed  # noqa: E402
from frida_bt.backends.ros2.motion import RosMotion  # noqa: E402
from frida_bt.errors import BackendError  # noqa: E402


class _Caller:
    """Answers every service call at once: success, unless its name is in ``refuse``."""

    def __init__(self) -> None:
        self.refuse: set[str] = set()
        self.deadlines = SimpleNamespace(quick=1.0)
        self.sent: list[str] = []

    def call(self, name: str, srv: Any, endpoint: str, request: Any, answer: Any, *, deadline: float,
             on_cancel: Any = None) -> Any:
        self.sent.append(name)
        try:
            return done(name, answer(SimpleNamespace(success=name not in self.refuse, message="")))
        except BackendError as e:
            return failed(name, e.failure.kind, e.failure.code, e.failure.message)


def _finish(job: Any) -> JobStatus:
    for _ in range(10):  # a chain of answered calls ends within a few polls
        status = job.poll()
        if status is not JobStatus.RUNNING:
            return status
    return status


def test_attached_follows_the_confirmed_attaches_detaches_and_removals() -> None:
    caller = _Caller()
    motion = RosMotion(caller, joints=None, extensions=False)  # type: ignore[arg-type]
    assert motion.attached() == ()
    assert motion.attach("can").poll() is JobStatus.SUCCEEDED and motion.attached() == ("can",)
    assert motion.attach("bottle").poll() is JobStatus.SUCCEEDED
    assert motion.attached() == ("bottle", "can")
    assert motion.detach("can").poll() is JobStatus.SUCCEEDED and motion.attached() == ("bottle",)
    caller.refuse.add("detach bottle")  # a refused detach leaves it attached
    assert motion.detach("bottle").poll() is JobStatus.FAILED and motion.attached() == ("bottle",)
    assert _finish(motion.remove_objects(["bottle"])) is JobStatus.SUCCEEDED
    assert motion.attached() == ("bottle",)  # not include_attached: the attached copy stays
    assert _finish(motion.remove_objects(None, include_attached=True)) is JobStatus.SUCCEEDED
    assert motion.attached() == () and caller.sent[-1] == "remove all"
