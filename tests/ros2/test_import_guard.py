"""Without ROS 2 the ros2 backend fails to import with a usage error that names the install command.

ROS' absence is simulated by blocking the modules in ``sys.modules`` (an import of a module mapped to
None raises ImportError, and find_spec refuses it), so these tests run the same with and without ROS.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import importlib.util
import sys

import pytest

from frida_bt.backends import BackendUnavailable, make_backends
from frida_bt.errors import UsageError


def _forget_backend(monkeypatch: pytest.MonkeyPatch) -> None:
    """Drop the ros2 backend modules from sys.modules for this test (monkeypatch puts them back)."""
    for name in [n for n in sys.modules if n == "frida_bt.backends.ros2" or n.startswith("frida_bt.backends.ros2.")]:
        monkeypatch.delitem(sys.modules, name)


def _block(monkeypatch: pytest.MonkeyPatch, package: str) -> None:
    """Make ``package`` and its submodules unimportable, as if not installed, even where tests imported them."""
    for name in [n for n in sys.modules if n == package or n.startswith(f"{package}.")] + [package]:
        monkeypatch.setitem(sys.modules, name, None)


def _pretend_installed(monkeypatch: pytest.MonkeyPatch, package: str) -> None:
    """Make find_spec find ``package`` where it is not installed (the guard looks, it does not import)."""
    real = importlib.util.find_spec

    def find_spec(name: str, package_: str | None = None) -> importlib.machinery.ModuleSpec | None:
        return importlib.machinery.ModuleSpec(name, None) if name == package else real(name, package_)

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)


@pytest.mark.parametrize(("blocked", "what"), [
    (("rclpy",), "ROS 2 (rclpy) is not installed"),
    (("frida_interfaces",), "frida_interfaces package is not built"),
    (("rclpy", "frida_interfaces"), "ROS 2 (rclpy) is not installed"),
])
def test_import_without_ros_names_what_is_missing_and_the_install_command(monkeypatch, blocked, what):
    _forget_backend(monkeypatch)
    if "rclpy" not in blocked:
        _pretend_installed(monkeypatch, "rclpy")  # so the test runs the same where ROS is absent
    for name in blocked:
        _block(monkeypatch, name)
    with pytest.raises(BackendUnavailable) as caught:
        importlib.import_module("frida_bt.backends.ros2")
    message = str(caught.value)
    assert message.startswith("backend 'ros2' is not available: ")
    assert what in message
    assert "`make ros2`" in message
    assert "tools/bootstrap_ros2.sh" in message
    assert isinstance(caught.value, UsageError)  # the CLI prints it and exits 2, no traceback


def test_submodules_fail_the_same_way(monkeypatch):
    _forget_backend(monkeypatch)
    _block(monkeypatch, "rclpy")
    with pytest.raises(BackendUnavailable, match="make ros2"):
        importlib.import_module("frida_bt.backends.ros2.isolation")


def test_missing_requirement_is_none_where_ros_is_installed():
    pytest.importorskip("rclpy", reason="ROS 2 is not installed here")
    pytest.importorskip("frida_interfaces.action", reason="frida_interfaces is not built here")
    from frida_bt.backends import ros2

    assert ros2.missing_requirement() is None


def test_backend_ros2_without_ros_is_a_usage_error(monkeypatch):
    """--backend ros2 reaches the same message through make_backends (the ros2 bundle is registered there)."""
    _forget_backend(monkeypatch)
    _block(monkeypatch, "rclpy")
    from frida_bt.backends import BACKENDS

    if "ros2" not in BACKENDS:
        pytest.skip("the ros2 bundle is not registered in frida_bt.backends yet")
    with pytest.raises(BackendUnavailable, match="make ros2"):
        make_backends("ros2", seed=0)
