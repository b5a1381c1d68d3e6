"""Grasp generation: a cluster in, ranked grasps out (FRIDA's gpd_service).

Unlike FRIDA, the ranking is kept as the backend returns it (best first, with
scores) and no random subset is taken: trees iterate the candidates in order
with ``try_each``.
"""

from __future__ import annotations

from dataclasses import dataclass

from frida_bt.backends.base import Job
from frida_bt.behaviours.base import BEHAVIOURS, Action, Port, param
from frida_bt.blackboard import keys
from frida_bt.types import Code, Failure, FailureKind, Grasp


@BEHAVIOURS.register("generate_grasps")
class GenerateGrasps(Action):
    """Generate ranked grasps of the cluster for one approach config."""

    @dataclass(frozen=True)
    class Params:
        config: str = param("top", doc="approach config", choices=("top", "frontal", "shelf", "low"))
        max_candidates: int = param(5, doc="keep at most this many, best first", min=1, max=50)

    CLUSTER = Port("cluster", keys.CLUSTER, doc="the object's cluster")
    GRASPS = Port("grasps", keys.GRASPS, doc="ranked grasps, best first")
    inputs = (CLUSTER,)
    outputs = (GRASPS,)
    needs = ("grasping",)

    def start(self) -> Job[tuple[Grasp, ...]]:
        """Ask the grasp generator."""
        cluster = self.read(self.CLUSTER)
        return self.backends.grasping.grasps(cluster, self.params.config, self.params.max_candidates)

    def finish(self, value: tuple[Grasp, ...]) -> Failure | None:
        """Reject an empty list; keep the backend's ranking, sorted defensively by score."""
        if not value:
            return Failure(FailureKind.PLANNING, Code.NO_GRASP, f"no {self.params.config} grasp found")
        ranked = tuple(sorted(value, key=lambda g: -g.score))[: self.params.max_candidates]
        self.write(self.GRASPS, ranked)
        return None
