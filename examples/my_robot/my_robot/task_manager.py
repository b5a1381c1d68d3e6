"""my_robot's task manager: a py_trees host tree with frida's pick as one child.

The host owns the loop: it builds its own tree around ``load_tree("frida:pick.yaml")``,
sets it up with frida's backends, and ticks it.  Between ticks it advances the
clock (fakes) or steps the physics (sim), as docs/embedding.md describes.

    python -m my_robot.task_manager bottle --backend sim --seed 3
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from frida_bt import load_tree
from frida_bt.backends import make_backends

HERE = Path(__file__).resolve().parent
KITCHEN = HERE.parent / "scenes" / "kitchen.yaml"
DT = 0.02
"""Seconds of sim time between ticks (the host's control period)."""
MAX_TICKS = 30_000
"""10 minutes of sim time at DT: the host gives up after this.  On the sim, the ticks while a
compute Job runs take no sim time (``world.step`` returns 0, and in this tight loop waits for the
worker 4 times as long as the tick took, at most DT); a few hundred of them in a pick."""


class Announce(py_trees.behaviour.Behaviour):
    """The host's own leaf: say what it is about to do (here: remember it)."""

    def __init__(self, name: str, said: list[str], text: str) -> None:
        super().__init__(name)
        self.said, self.text = said, text

    def update(self) -> Status:
        self.said.append(self.text)
        return Status.SUCCESS


@dataclass
class Served:
    """What the host's run ended with."""

    status: Status
    said: list[str]
    picked: Any
    failure: Any
    ticks: int
    oracle: dict[str, Any] | None = None
    """The sim's ground truth about the object at the end (``lifted``, ``held``, ...); None on the fakes."""


def build_host(obj: str, said: list[str]) -> tuple[py_trees.composites.Sequence, Any]:
    """Return the host tree (announce, frida's pick, report) and the pick subtree."""
    pick = load_tree("frida:pick.yaml", object=obj)
    host = py_trees.composites.Sequence("fetch", memory=True, children=[
        Announce("announce", said, f"fetching the {obj}"),
        pick,
        Announce("report", said, f"got the {obj}"),
    ])
    return host, pick


def fetch(obj: str, *, backend: str = "fake", seed: int = 0, scene: str | Path | None = None) -> Served:
    """Run the host tree to its end on ``backend`` and return what it ended with."""
    said: list[str] = []
    host, pick = build_host(obj, said)
    tree = py_trees.trees.BehaviourTree(host)
    options = {"scene": str(scene or KITCHEN)} if backend == "sim" else {}
    backends = make_backends(backend, seed=seed, **options)
    world = backends.world
    try:
        tree.setup(**backends)
        ticks = 0
        while host.status not in (Status.SUCCESS, Status.FAILURE) and ticks < MAX_TICKS:
            tree.tick()
            ticks += 1
            if world is not None:
                world.step(DT)  # the sim's clock follows its physics
            else:
                backends.clock.advance(DT)
        picked = pick.outputs().get("pick_result")
        failure = pick.last_failure() if host.status != Status.SUCCESS else None
        oracle = world.oracle(obj) if world is not None else None
        return Served(host.status, said, picked, failure, ticks, oracle)
    finally:
        tree.shutdown()
        if world is not None:
            world.close()


def main(argv: list[str] | None = None) -> int:
    """Fetch one object and print the outcome; exit 0 on success."""
    parser = argparse.ArgumentParser(prog="my_robot.task_manager")
    parser.add_argument("object")
    parser.add_argument("--backend", default="fake")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    served = fetch(args.object, backend=args.backend, seed=args.seed)
    print(served.status.value, "; ".join(served.said), served.failure or "")
    return 0 if served.status == Status.SUCCESS else 1


if __name__ == "__main__":
    raise SystemExit(main())
