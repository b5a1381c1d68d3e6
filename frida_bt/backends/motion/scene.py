"""The planning scene: collision primitives, attached objects and the occupancy map.

FRIDA's MoveIt planning scene in plain data.  ``PlannedMotion`` edits it
(add/remove/attach/detach/clear_octomap/update_octomap); ``CollisionChecker``
rebuilds its coal model whenever ``version`` changes.  Primitives are grown by
``padding`` on every side when turned into geometry, in both the exact and the
broad-phase model.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from frida_bt.backends.motion.octomap import OccupancyMap
from frida_bt.types import CollisionObject, Pose

SHAPES = ("box", "sphere", "cylinder")


@dataclass(frozen=True)
class AttachedObject:
    """A scene object carried by the gripper.

    Attributes:
        obj: the object, its pose expressed in the joint-6 frame.
        joint: parent joint index (6: the wrist that carries the gripper).
    """

    obj: CollisionObject
    joint: int = 6


class PlanningScene:
    """Objects by id, attached objects by id, and an :class:`OccupancyMap`.

    Args:
        padding: growth of every primitive on each side, metres.
        octomap_resolution: voxel edge of the occupancy map, metres.
        fixed: parts of the robot outside the arm's model (FRIDA's mobile base, which its
            URDF gives MoveIt): scene objects that no remove takes away.
    """

    def __init__(self, padding: float = 0.005, octomap_resolution: float = 0.02,
                 fixed: Sequence[CollisionObject] = ()) -> None:
        self.padding = float(padding)
        self.objects: dict[str, CollisionObject] = {}
        self.attached: dict[str, AttachedObject] = {}
        self.octomap = OccupancyMap(octomap_resolution)
        self._version = 0
        self.add(fixed)
        self.fixed = frozenset(o.id for o in fixed)

    @property
    def version(self) -> int:
        """Changes whenever anything in the scene changes."""
        return self._version * 1_000_003 + self.octomap.version

    def add(self, objects: Iterable[CollisionObject]) -> None:
        """Add or replace objects by id.

        Raises:
            ValueError: on an unknown shape or a wrong number of dimensions.
        """
        for obj in objects:
            _check_shape(obj)
            self.objects[obj.id] = obj
        self._version += 1

    def remove(self, ids: Sequence[str] | None, include_attached: bool = False) -> None:
        """Remove the named objects (all when ``ids`` is None) but the fixed ones; attached ones only if asked."""
        names = list(self.objects) if ids is None else list(ids)
        for name in names:
            if name not in self.fixed:
                self.objects.pop(name, None)
        if include_attached:
            for name in list(self.attached) if ids is None else names:
                self.attached.pop(name, None)
        self._version += 1

    def attach(self, object_id: str, joint_pose: np.ndarray) -> None:
        """Move ``object_id`` from the scene onto the wrist.

        Args:
            object_id: a scene object.
            joint_pose: 4x4 link_base <- joint 6 frame at the moment of attaching.

        Raises:
            KeyError: when the object is not in the scene.
        """
        obj = self.objects.pop(object_id)
        local = np.linalg.inv(joint_pose) @ obj.pose.matrix()
        self.attached[object_id] = AttachedObject(replace(obj, pose=Pose.from_matrix(local, frame="joint6")))
        self._version += 1

    def detach(self, object_id: str, joint_pose: np.ndarray) -> None:
        """Leave an attached object in the scene where the wrist holds it now.

        Raises:
            KeyError: when the object is not attached.
        """
        held = self.attached.pop(object_id)
        world = joint_pose @ held.obj.pose.matrix()
        self.objects[object_id] = replace(held.obj, pose=Pose.from_matrix(world))
        self._version += 1

    def carve_boxes(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Return (box <- link_base, half sizes) bounding every scene object, for octomap carving."""
        out = []
        for obj in self.objects.values():
            out.append((np.linalg.inv(obj.pose.matrix()), bounding_half_sizes(obj) + self.padding))
        return out


def bounding_half_sizes(obj: CollisionObject) -> np.ndarray:
    """Half sizes of the object's box in its own frame, metres (z = cylinder axis)."""
    if obj.shape == "box":
        return np.asarray(obj.dimensions, dtype=float) / 2.0
    if obj.shape == "sphere":
        return np.full(3, float(obj.dimensions[0]))
    radius, height = obj.dimensions
    return np.array([radius, radius, height / 2.0])


def _check_shape(obj: CollisionObject) -> None:
    wanted = {"box": 3, "sphere": 1, "cylinder": 2}
    if obj.shape not in wanted:
        raise ValueError(f"collision object '{obj.id}': unknown shape '{obj.shape}'; known: {', '.join(SHAPES)}")
    if len(obj.dimensions) != wanted[obj.shape] or min(obj.dimensions) <= 0:
        raise ValueError(
            f"collision object '{obj.id}': a {obj.shape} needs {wanted[obj.shape]} positive dimensions, "
            f"got {obj.dimensions}"
        )
