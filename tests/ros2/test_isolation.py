"""The loopback environment and the child-process fixture every ROS test relies on."""

from __future__ import annotations

import os
import random
import signal
import time

import pytest

from frida_bt.backends import BackendUnavailable
from frida_bt.errors import UsageError

try:
    from frida_bt.backends.ros2 import isolation
except BackendUnavailable as missing:
    pytest.skip(str(missing), allow_module_level=True)


def test_loopback_env_confines_discovery_and_keeps_a_chosen_domain():
    env = isolation.loopback_env({"PATH": "/bin", "ROS_DOMAIN_ID": "42"})
    assert env == {"PATH": "/bin", "ROS_DOMAIN_ID": "42", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                   "ROS_LOCALHOST_ONLY": "1"}


def test_loopback_env_draws_a_domain_other_than_the_default():
    domains = {int(isolation.loopback_env({})["ROS_DOMAIN_ID"]) for _ in range(200)}
    assert 0 not in domains
    assert domains <= set(range(1, 102)) | set(range(215, 233))
    assert len(domains) > 20  # drawn, not fixed


def test_loopback_env_does_not_change_its_base():
    base = {"ROS_DOMAIN_ID": ""}
    env = isolation.loopback_env(base, domain=7)
    assert env["ROS_DOMAIN_ID"] == "7" and base == {"ROS_DOMAIN_ID": ""}


def test_apply_loopback_sets_the_mapping_and_returns_the_domain():
    environ: dict[str, str] = {}
    assert isolation.apply_loopback(environ, domain=9) == 9
    assert environ == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_LOCALHOST_ONLY": "1", "ROS_DOMAIN_ID": "9"}


def test_this_session_runs_on_loopback_with_its_leased_domain(ros_domain):
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert os.environ["ROS_LOCALHOST_ONLY"] == "1"
    assert os.environ["ROS_DOMAIN_ID"] == str(ros_domain)


def test_leases_are_exclusive_until_released(tmp_path):
    rng = random.Random(3)
    leases = [isolation.lease_domain(rng, lock_dir=tmp_path) for _ in range(10)]
    assert len({lease.domain for lease in leases}) == 10
    first = leases[0]
    first.release()
    first.release()  # idempotent
    again = [isolation.lease_domain(random.Random(3), lock_dir=tmp_path)]
    assert again[0].domain == first.domain  # the same draw order finds the freed id first
    for lease in leases[1:] + again:
        lease.release()


def test_leases_run_out_with_a_clear_error(tmp_path):
    held = [isolation.lease_domain(lock_dir=tmp_path) for _ in range(119)]
    with pytest.raises(RuntimeError, match="all 119 ROS domain ids are leased"):
        isolation.lease_domain(lock_dir=tmp_path)
    for lease in held:
        lease.release()


@pytest.mark.parametrize("env", [{}, {"ROS_LOCALHOST_ONLY": "1"}, {"ROS_DOMAIN_ID": " "}])
def test_check_isolated_refuses_discovery_on_every_interface(env):
    with pytest.raises(UsageError, match="ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"):
        isolation.check_isolated(env)


@pytest.mark.parametrize("env", [{"ROS_AUTOMATIC_DISCOVERY_RANGE": "localhost"}, {"ROS_DOMAIN_ID": "12"}])
def test_check_isolated_accepts_loopback_or_a_chosen_domain(env):
    isolation.check_isolated(env)


# ---------------------------------------------------------------- the ros_processes fixture


def test_child_gets_the_loopback_env_and_its_output_lands_in_a_file(ros_processes, ros_domain):
    child = ros_processes.python(
        "import os\nfor k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_LOCALHOST_ONLY', 'ROS_DOMAIN_ID'):"
        " print(k, os.environ[k])\n", name="env", timeout=60)
    assert child.wait(60) == 0
    assert child.output().split() == ["ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST", "ROS_LOCALHOST_ONLY", "1",
                                      "ROS_DOMAIN_ID", str(ros_domain)]
    assert child.log.name == "env.log"


def test_child_that_ignores_sigterm_is_killed_after_the_grace_period(ros_processes):
    child = ros_processes.python(
        "import signal, time\nsignal.signal(signal.SIGTERM, signal.SIG_IGN)\nprint('ready', flush=True)\n"
        "time.sleep(600)\n", name="stubborn", timeout=120)
    assert child.wait_for_output("ready", 60)
    assert child.stop(grace=0.5) == -signal.SIGKILL
    assert child.killed


def test_child_ends_on_sigterm_without_a_kill(ros_processes):
    child = ros_processes.python("import time\nprint('ready', flush=True)\ntime.sleep(600)\n", timeout=120)
    assert child.wait_for_output("ready", 60)
    assert child.stop() == -signal.SIGTERM
    assert not child.killed


def test_hard_timeout_ends_a_child_by_itself(ros_processes):
    child = ros_processes.python("import time\ntime.sleep(600)\n", name="sleeper", timeout=1.0)
    start = time.monotonic()
    child.proc.wait(60)
    assert child.timed_out
    assert time.monotonic() - start < 30
    assert "timed out" in child.describe()


def test_kill_ends_a_child_at_once_and_marks_it_for_the_shm_clean(ros_processes):
    child = ros_processes.python("import time\nprint('ready', flush=True)\ntime.sleep(600)\n", timeout=120)
    assert child.wait_for_output("ready", 60)
    child.kill()
    assert child.proc.returncode == -signal.SIGKILL
    assert child.killed
    assert child.stop() == -signal.SIGKILL  # stopping a dead child is a no-op
