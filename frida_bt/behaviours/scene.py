"""Planning-scene leaves: collision objects, attach/detach, the occupancy map, the scan.

FRIDA's motion_planning_server services.  The target object's id is its
label (the perception contract), so attach/detach default to the target's
label when no ``object_id`` is given.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from frida_bt.backends.base import Job
from frida_bt.behaviours.base import BEHAVIOURS, Action, Leaf, Port, param
from frida_bt.backends.jobs import ChainJob
from frida_bt.blackboard import keys
from frida_bt.constants import SCAN_ANGLE_HORIZONTAL, SCAN_ANGLE_VERTICAL
from frida_bt.types import MotionOptions

ARM = frozenset({"arm"})


@BEHAVIOURS.register("add_collision_objects")
class AddCollisionObjects(Action):
    """Add the cluster's collision primitives (table, object, others) to the planning scene."""

    @dataclass(frozen=True)
    class Params:
        skip_object: bool = param(False, doc="leave the target itself out of the scene")

    CLUSTER = Port("cluster", keys.CLUSTER, doc="the cluster whose primitives to add")
    inputs = (CLUSTER,)
    needs = ("motion",)

    def start(self) -> Job[None]:
        """Add the primitives."""
        cluster = self.read(self.CLUSTER)
        objects = [o for o in cluster.primitives if not (self.params.skip_object and o.id == cluster.label)]
        return self.backends.motion.add_objects(objects)


@BEHAVIOURS.register("remove_collision_objects")
class RemoveCollisionObjects(Action):
    """Remove the named collision objects, or all of them."""

    @dataclass(frozen=True)
    class Params:
        ids: tuple[str, ...] = param((), doc="object ids to remove; empty = all")
        include_attached: bool = param(False, doc="also remove objects attached to the gripper")

    needs = ("motion",)
    safe_stop_step = True  # a safe stop clears what the tree added to the planning scene

    def start(self) -> Job[None]:
        """Remove them."""
        ids = list(self.params.ids) or None
        return self.backends.motion.remove_objects(ids, self.params.include_attached)


@BEHAVIOURS.register("clear_scene")
class ClearScene(Action):
    """Remove every collision object, attached ones included (start of every FRIDA action)."""

    needs = ("motion",)

    def start(self) -> Job[None]:
        """Remove all."""
        return self.backends.motion.remove_objects(None, True)


@BEHAVIOURS.register("clear_octomap")
class ClearOctomap(Action):
    """Empty the occupancy map built from camera clouds."""

    needs = ("motion",)

    def start(self) -> Job[None]:
        """Clear it."""
        return self.backends.motion.clear_octomap()


@BEHAVIOURS.register("scan_environment")
class ScanEnvironment(Action):
    """Sweep joint1 and joint5 and insert the camera cloud at each stop (shelf picks).

    FRIDA wrote this sweep (joint1 +-30 deg, joint5 -30 deg) but never called
    it; here it is a leaf a tree can use.  The arm returns to where it started.
    """

    @dataclass(frozen=True)
    class Params:
        # rounded: FRIDA's 30 deg read 29.999999999999996 back from radians in `frida-bt list`
        horizontal: float = param(round(math.degrees(SCAN_ANGLE_HORIZONTAL), 9), doc="joint1 sweep, deg", min=0.0,
                                  max=90.0)
        vertical: float = param(round(math.degrees(SCAN_ANGLE_VERTICAL), 9), doc="joint5 sweep, deg", min=0.0,
                                max=90.0)
        velocity: float = param(0.2, doc="velocity scaling 0..1", min=0.0, max=1.0)

    resources = frozenset({"arm", "camera"})
    needs = ("motion",)

    def start(self) -> Job[None]:
        """Chain look, move-and-look at each stop, then return."""
        motion = self.backends.motion
        home = tuple(motion.joints())
        h, v = math.radians(self.params.horizontal), math.radians(self.params.vertical)
        options = MotionOptions(velocity=self.params.velocity)
        steps: list[Callable[[], Job[Any]]] = [motion.update_octomap]
        for dj1, dj5 in ((h, 0.0), (-h, 0.0), (0.0, -v)):
            q = list(home)
            q[0] += dj1
            q[4] += dj5
            steps += [functools.partial(motion.move_joints, tuple(q), options), motion.update_octomap]
        steps.append(functools.partial(motion.move_joints, home, options))
        return ChainJob("scan_environment", steps)


OBJECT_TARGET = Port("target", keys.TARGET, required=False, doc="names the object when object_id is ''")
OBJECT_HELD = Port("pick_result", keys.PICK_RESULT, required=False, doc="names it when there is no target")
OBJECT_PORTS = (OBJECT_TARGET, OBJECT_HELD)
"""The ports that name a scene object when a leaf's ``object_id`` is '' (see :func:`object_named`)."""


def object_named(leaf: Leaf) -> str:
    """The leaf's ``object_id``, else the target's label, else the pick result's object; '' with none of them."""
    given: str = leaf.params.object_id
    if given:
        return given
    if leaf.ports.has("target"):
        return leaf.read(OBJECT_TARGET).label
    if leaf.ports.has("pick_result"):
        return leaf.read(OBJECT_HELD).object_name
    return ""


class _AttachBase(Action):
    """Attach or detach ``object_id``, else the target's label, else the picked object's name."""

    @dataclass(frozen=True)
    class Params:
        object_id: str = param("", doc="scene object id; '' = the target's label or the pick result's object")

    inputs = OBJECT_PORTS
    needs = ("motion",)

    def object_id(self) -> str:
        """Return the id to act on (reading the unwritten pick_result when nothing names one: MISSING_INPUT)."""
        return object_named(self) or self.read(OBJECT_HELD).object_name


@BEHAVIOURS.register("attach_object")
class AttachObject(_AttachBase):
    """Attach the object to the gripper so planning carries it."""

    def start(self) -> Job[None]:
        """Attach it."""
        return self.backends.motion.attach(self.object_id())


@BEHAVIOURS.register("detach_object")
class DetachObject(_AttachBase):
    """Detach the object and leave it in the scene where it is."""

    def start(self) -> Job[None]:
        """Detach it."""
        return self.backends.motion.detach(self.object_id())


@BEHAVIOURS.register("remove_object")
class RemoveObject(_AttachBase):
    """Take the object out of the planning scene, attached or not.

    What a failed detach falls back on once the gripper has let go: the object must not stay
    attached to a hand that no longer holds it (planning would carry it, and the next
    attach of the same object would fail).
    """

    def start(self) -> Job[None]:
        """Remove it, attached included."""
        return self.backends.motion.remove_objects([self.object_id()], True)
