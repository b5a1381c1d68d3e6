"""frida_bt served over real DDS: FRIDA's task_manager -> serve manipulation -> serve sim.

Three processes on loopback (a random domain, hard timeouts, each ended by its pid): ``serve sim``
(the simulated FRIDA's lower nodes), ``serve manipulation --backend ros2`` (the trees, driving
serve sim through the ros2 backend) and a stand-in for FRIDA's task_manager that knows only rclpy
and frida_interfaces (serve_task_manager.py).  The served oracle judges the outcome.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.sim]

HERE = Path(__file__).resolve().parent
SCENE, SEED = "default", 1
"""A scene where PICK then PLACE of the bottle succeed in one process too (seed 1)."""
START_S = 180.0
"""Building the world and discovering each other on a loaded 2-core machine, seconds."""
GOAL_S = 240.0
"""One goal's limit in the stand-in, seconds (FRIDA waits 60 s for a pick; a loaded machine is slower)."""
LOST_BOUND_S = 60.0
"""A goal whose serve sim was killed must end this soon after the kill, seconds."""
TYPED = ("BACKEND_UNAVAILABLE", "TIMEOUT", "SERVER_LOST")
SHORT_LEASE = HERE / "short_lease.xml"


def _servers(ros_processes, tmp_path: Path, sim_env: dict[str, str] | None = None):
    sim = ros_processes.frida_bt("serve", "sim", "--scene", SCENE, "--seed", str(SEED), name="serve_sim",
                                 timeout=600.0, env=sim_env)
    assert sim.wait_for_output("serve sim: ready", START_S), sim.describe()
    manipulation = ros_processes.frida_bt("serve", "manipulation", "--backend", "ros2", name="serve_manipulation",
                                          timeout=600.0)
    assert manipulation.wait_for_output("serve manipulation: ready", START_S), manipulation.describe()
    return sim, manipulation


def _task_manager(ros_processes, *args: str):
    return ros_processes.spawn([sys.executable, str(HERE / "serve_task_manager.py"), *args,
                                "--result-timeout", str(GOAL_S)], name="task_manager", timeout=GOAL_S * 2 + 120)


def _goals(child) -> list[dict]:
    return [json.loads(line) for line in child.output().splitlines() if line.startswith("{")]


def test_task_manager_picks_then_places_through_both_servers(ros_processes, tmp_path: Path) -> None:
    _servers(ros_processes, tmp_path)
    tm = _task_manager(ros_processes, "pick:bottle", "oracle", "place", "oracle")
    assert tm.wait(2 * GOAL_S + 60) == 0, tm.describe()
    pick, held, place, placed = _goals(tm)
    assert pick["succeeded"] and pick["success"] == 1, json.dumps(pick)  # a str: shown whole on failure
    assert any("/pick/" in f for f in pick["feedback"]), pick["feedback"]  # the running node's path
    held = held["oracle"]
    assert held["target"] == "bottle" and held["held"] and held["lifted"], held
    assert place["succeeded"] and place["success"] == 1, json.dumps(place)
    placed = placed["oracle"]
    assert placed["placed_on"] == "table" and placed["placed_upright"] and placed["placed_ok"], placed
    assert not placed["held"] and placed["arm_collisions"] == [], placed


def test_a_cancel_mid_motion_stops_the_arm_and_ends_the_goal_canceled(ros_processes, tmp_path: Path) -> None:
    _, manipulation = _servers(ros_processes, tmp_path)
    tm = _task_manager(ros_processes, "pick:bottle", "--cancel-when-moving")
    assert tm.wait(GOAL_S + 60) == 0, tm.describe()
    (goal,) = _goals(tm)
    assert goal["cancel_sent"], goal
    assert goal["canceled"] and goal["success"] == 0, goal
    assert goal["moved_after_end"] < 1e-3, goal  # joint_states stopped changing
    assert "CANCELED" in goal["feedback"][-1], goal["feedback"][-1:]
    assert "goal failed" in manipulation.output() and "CANCELED" in manipulation.output()


def test_killing_serve_sim_mid_goal_ends_it_aborted_with_a_typed_failure(ros_processes, tmp_path: Path) -> None:
    # a 2 s DDS lease: the client sees serve sim leave the graph seconds after the kill (default 20 s)
    sim, manipulation = _servers(ros_processes, tmp_path, {"FASTDDS_DEFAULT_PROFILES_FILE": str(SHORT_LEASE)})
    tm = _task_manager(ros_processes, "pick:bottle", "--say-when-moving")
    # mid-goal by what the arm does, not by a wall-clock guess (a quiet machine picks in under 3 s)
    assert tm.wait_for_output("arm moving", START_S), tm.describe()
    sim.kill()
    killed = time.monotonic()
    assert tm.wait(LOST_BOUND_S + 30) == 0, tm.describe()
    ended = time.monotonic() - killed
    (goal,) = _goals(tm)
    assert goal["aborted"] and goal["success"] == 0, goal
    last = goal["feedback"][-1]
    assert last.startswith("FAILURE ") and any(code in last for code in TYPED), last
    assert ended < LOST_BOUND_S, ended
    assert "goal failed" in manipulation.output()


def test_serve_manipulation_on_the_embedded_sim_refuses_pick_closest_then_picks(ros_processes) -> None:
    server = ros_processes.frida_bt("serve", "manipulation", "--backend", "sim", "--seed", str(SEED),
                                    name="serve_manipulation", timeout=600.0)
    assert server.wait_for_output("serve manipulation: ready", START_S), server.describe()
    tm = _task_manager(ros_processes, "pick_closest", "pick:bottle")
    assert tm.wait(2 * GOAL_S + 60) == 0, tm.describe()
    refused, pick = _goals(tm)
    assert refused["aborted"] and refused["success"] == 0, refused
    assert pick["succeeded"] and pick["success"] == 1, pick
    # the first goal's only feedback may go out before the client's feedback topic matched: the log says it
    assert "goal refused: FAILURE MISSING_INPUT at manipulation_action_server" in server.output()
    assert "goal succeeded: manipulation.yaml task_type=pick object=bottle" in server.output()


RESET_SCRIPT = """
import json, time
from rosgraph_msgs.msg import Clock
from frida_bt.bench.ros2 import SimControl

control = SimControl()
seen = []
control.ros.subscribe(Clock, "/clock", lambda m: seen.append(m.clock.sec + m.clock.nanosec * 1e-9))
deadline = time.monotonic() + 60
while not seen and time.monotonic() < deadline:
    time.sleep(0.05)
before = max(seen)
first = control.oracle()
control.reset("default", 2)
n = len(seen)
while len(seen) < n + 5 and time.monotonic() < deadline:
    time.sleep(0.05)
print("RESET " + json.dumps({"before": before, "after": seen[n:], "first": first, "second": control.oracle()}))
control.close()
"""


def test_reset_rebuilds_the_world_and_clock_goes_on(ros_processes) -> None:
    sim = ros_processes.frida_bt("serve", "sim", "--seed", "1", name="serve_sim", timeout=300.0)
    assert sim.wait_for_output("serve sim: ready", START_S), sim.describe()
    child = ros_processes.python(RESET_SCRIPT, name="reset", timeout=180.0)
    assert child.wait(180.0) == 0, child.describe()
    line = [x for x in child.output().splitlines() if x.startswith("RESET ")][-1]
    got = json.loads(line[len("RESET "):])
    assert got["after"] and min(got["after"]) >= got["before"]  # ROS time never runs backwards
    assert got["second"]["target"] and not got["second"]["held"]
    assert "reset to scene default seed 2" in sim.output()
