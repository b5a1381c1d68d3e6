"""The ros2 bundle's options: bad ones are usage errors before any node starts."""

from __future__ import annotations

import pytest

from frida_bt.backends import make_backends
from frida_bt.errors import UsageError

pytestmark = pytest.mark.ros
pytest.importorskip("rclpy", reason="ROS 2 is not installed")
pytest.importorskip("frida_interfaces.action", reason="frida_interfaces is not built")


@pytest.mark.parametrize("kwargs,message", [
    ({"scene": "pour"}, "--scene does not apply"),
    ({"gui": True}, "--gui does not apply"),
    ({"inject": "detect=miss"}, "--inject does not apply"),
    ({"speed": 2}, "unknown option(s) speed; known: wait, clock"),
    ({"clock": "sim"}, "clock must be one of auto, ros, wall"),
    ({"deadlines": {"motoin": 3}}, "unknown deadline(s) motoin; known: discovery"),
    ({"wait": 0}, "wait must be positive"),
])
def test_bad_options_are_usage_errors(kwargs, message):
    with pytest.raises(UsageError) as e:
        make_backends("ros2", seed=0, **kwargs)
    assert message in str(e.value)


def test_bad_wait_in_the_environment_names_the_variable(monkeypatch):
    monkeypatch.setenv("FRIDA_BT_ROS2_WAIT", "soon")
    with pytest.raises(UsageError, match="FRIDA_BT_ROS2_WAIT must be seconds, got 'soon'"):
        make_backends("ros2", seed=0)
