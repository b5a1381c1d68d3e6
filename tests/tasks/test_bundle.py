"""The sim bundle: what it builds, its options, its clock and the oracle's target."""

from __future__ import annotations

import pytest

from frida_bt.backends import default_backend, make_backends
from frida_bt.errors import UsageError
from frida_bt.types import Point

pytestmark = pytest.mark.sim


def test_sim_is_the_default_backend() -> None:
    assert default_backend() == "sim"


def test_bundle_gives_every_backend_and_a_clock_on_world_time() -> None:
    kwargs = make_backends("sim", seed=3, scene="default")
    world = kwargs["world"]
    try:
        assert {"perception", "grasping", "placing", "motion", "gripper", "clock", "rng", "recorder"} <= set(kwargs)
        before = kwargs["clock"].now()
        advanced = world.step(world.control_period)
        assert kwargs["clock"].now() == pytest.approx(before + advanced)
    finally:
        world.close()


def test_clustering_a_label_makes_it_the_oracle_target() -> None:
    kwargs = make_backends("sim", seed=3, scene="default")
    world = kwargs["world"]
    try:
        assert world.target == "bottle"
        can = world.objects["can"].pose().position
        kwargs["perception"].pick_cloud("can", Point(can))
        assert world.oracle()["target"] == "can"
    finally:
        world.close()


def test_unknown_option_lists_the_known_ones() -> None:
    with pytest.raises(UsageError, match="unknown option.*colour.*known: camera_width"):
        make_backends("sim", seed=0, colour="red")
