"""PICK then PLACE sent as two goals, as FRIDA's task_manager sends them, on one sim world.

The calls are serve manipulation's own (serve/tasks.py's TaskPlanner: the PICK holds its object for
the place, the PLACE gets the kept pick result and looks from where it is held), run in this process
on one world, without ROS: what the three-process test does over DDS, over 20 seeds.
"""

from __future__ import annotations

import pytest

from frida_bt.serve.tasks import PICK, PLACE, Goal, TaskPlanner

pytestmark = [pytest.mark.sim, pytest.mark.slow]


@pytest.mark.parametrize("seed", range(20))
def test_a_pick_then_a_place_as_two_goals_places_the_bottle_upright(seed: int) -> None:
    from frida_bt.backends import make_backends
    from frida_bt.runtime import run

    backends = make_backends("sim", seed=seed)
    planner = TaskPlanner()
    try:
        results = []
        for goal in (Goal(PICK, object_name="bottle"), Goal(PLACE)):
            call = planner.call_for(goal)
            result = run(call.tree, call.params, backends=backends, seed=seed, inputs=call.inputs or None,
                         max_sim_time=600.0)
            planner.finished(goal, result.ok, result.outputs)
            results.append(result)
    finally:
        backends.close()
    pick, place = results
    assert pick.ok and pick.oracle["held"] and pick.oracle["lifted"], (pick.failure, pick.oracle)
    assert place.ok, place.failure
    assert place.oracle["placed_on"] == "table" and place.oracle["placed_upright"] and place.oracle["placed_ok"]
    assert not place.oracle["held"] and place.oracle["arm_collisions"] == [], place.oracle
