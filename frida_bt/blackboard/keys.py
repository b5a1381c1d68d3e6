"""The blackboard keys trees wire between behaviours, with their types.

Keys are relative names (``grasps``); each run puts them under its own
namespace (``/frida/pick_1/grasps``) so two trees in one process never share
state.  A port's default key is one of these; a tree may remap a port to any
other name, and the validator then checks that every use of that name agrees
on the type.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from frida_bt.types import Cluster, DescentResult, Detection, Failure, Grasp, PickResult, PlaneCloud, Point, Pose
from frida_bt.types import PourPlan


T = TypeVar("T")


@dataclass(frozen=True)
class Key(Generic[T]):
    """A blackboard key: relative name, value type, and whether it holds a tuple of that type.

    ``T`` is what the key holds (``Key[Grasp]``; ``Key[tuple[Grasp, ...]]`` for a ``many`` key), so a
    leaf's typed reads and writes of a port wired to it are checked (:meth:`frida_bt.behaviours.base.Leaf.read`).
    """

    name: str
    type: type[Any]
    many: bool = False
    doc: str = ""

    @property
    def type_name(self) -> str:
        """Human name of the value type, e.g. 'Grasp' or 'tuple[Grasp, ...]'."""
        return f"tuple[{self.type.__name__}, ...]" if self.many else self.type.__name__

    def accepts(self, value: object) -> bool:
        """Return whether ``value`` may be stored under this key."""
        if self.many:
            return isinstance(value, tuple) and all(isinstance(v, self.type) for v in value)
        return isinstance(value, self.type)


TARGET: Key[Detection] = Key("target", Detection, doc="the detected object: label, 3-D point, score, bbox")
CLUSTER: Key[Cluster] = Key("cluster", Cluster, doc="the target's cluster, plane and collision primitives")
GRASPS: Key[tuple[Grasp, ...]] = Key("grasps", Grasp, many=True, doc="ranked grasp candidates, best first")
GRASP: Key[Grasp] = Key("grasp", Grasp, doc="the grasp being tried")
PICK_RESULT: Key[PickResult] = Key("pick_result", PickResult, doc="what pick hands to place and pour")
PLANE: Key[PlaneCloud] = Key("plane", PlaneCloud, doc="the support plane for placing")
PLACE_POINTS: Key[tuple[Point, ...]] = Key("place_points", Point, many=True, doc="ranked place points, best first")
PLACE_POINT: Key[Point] = Key("place_point", Point, doc="the place point being tried")
FLAT_POSE: Key[Pose] = Key("flat_pose", Pose, doc="averaged flat-object (cutlery) grasp pose")
BOWL: Key[Detection] = Key("bowl", Detection, doc="the pour target")
BOWL_CLUSTER: Key[Cluster] = Key("bowl_cluster", Cluster, doc="the pour target's cluster")
POUR_PLANS: Key[tuple[PourPlan, ...]] = Key("pour_plans", PourPlan, many=True,
                                            doc="ranked ways to hold the container over the bowl, best first")
POUR_PLAN: Key[PourPlan] = Key("pour_plan", PourPlan, doc="the pour plan being tried")
HAND_POINT: Key[Point] = Key("hand_point", Point, doc="where a person's hand is, for go_to_hand")
DESCENT: Key[DescentResult] = Key("descent", DescentResult, doc="result of the last force-guarded descent")
EE_TARGET: Key[Pose] = Key("ee_target", Pose,
                           doc="the gripper_grasp_frame pose the last pose move commanded (lift starts from it)")
CLOSE_TARGET: Key[Detection] = Key("close_target", Detection, doc="the object a place should land close to")
PLACED: Key[Detection] = Key("placed", Detection, doc="the placed object as object_on_table saw it")
LAST_FAILURE: Key[Failure] = Key("last_failure", Failure, doc="the most recent failure recorded in this run")

ALL_KEYS: dict[str, Key[Any]] = {
    k.name: k for k in globals().values() if isinstance(k, Key)
}
"""Every well-known key by name."""
