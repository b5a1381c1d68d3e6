"""OracleTarget: the world side follows what the task backends say the task is about."""

from __future__ import annotations

from types import SimpleNamespace

from frida_bt.backends.sim.target import OracleTarget


class Book:
    """The bits of a SimWorld OracleTarget keeps: objects by name, the target, what is attached."""

    def __init__(self, **objects: tuple[str, tuple[float, float, float]]) -> None:
        self.objects = {name: SimpleNamespace(label=label, pose=lambda at=at: SimpleNamespace(position=at))
                        for name, (label, at) in objects.items()}
        self.target: str | None = None
        self.attached: set[str] = set()

    def attach(self, name: str) -> None:
        self.attached.add(name)

    def detach(self, name: str) -> None:
        self.attached.discard(name)


def test_a_pick_of_a_label_targets_the_object_with_it_nearest_the_pick_point() -> None:
    world = Book(cup_1=("cup", (0.4, 0.0, 0.1)), cup_2=("cup", (0.1, -0.5, 0.1)), can=("can", (0.0, -0.5, 0.1)))
    target = OracleTarget(world)  # a stand-in for the SimWorld
    target.picking("cup", (0.12, -0.48, 0.1))
    assert world.target == "cup_2"
    target.picking("cup", None)  # a flat grasp says no point: the first object with the label
    assert world.target == "cup_1"
    target.picking("plate", (0.0, 0.0, 0.0))  # nothing with that label: the target stays
    assert world.target == "cup_1"


def test_an_attach_of_a_world_object_holds_and_targets_it_and_then_picks_change_nothing() -> None:
    world = Book(can=("can", (0.0, -0.5, 0.1)), bottle=("bottle", (0.2, -0.5, 0.1)))
    target = OracleTarget(world)  # a stand-in for the SimWorld
    target.attached("table")  # a planning-scene object that is no world object
    assert world.attached == set() and world.target is None
    target.attached("can")
    assert world.attached == {"can"} and world.target == "can"
    target.picking("bottle", (0.2, -0.5, 0.1))  # while something is held, a pick names no new target
    assert world.target == "can"
    target.detached("can")
    assert world.attached == set()
