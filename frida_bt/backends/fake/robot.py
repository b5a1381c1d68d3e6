"""Fake Motion and Gripper over the fake world.

A pose move sets the commanded TCP (a held object follows); a joint move
forgets the TCP (no FK here).  Closing at an object grabs it and reports
contact; the scripted 'slip' reports no contact and holds nothing, also from
``state()`` (a slip during a lift).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from frida_bt.backends.fake.world import TABLE_Z, FakeObject, FakeWorld
from frida_bt.constants import GRIPPER_MAX_OPENING, PICK_MAX_DISTANCE
from frida_bt.errors import BackendError
from frida_bt.types import Code, CollisionObject, DescentResult, FailureKind, GripperState, MotionOptions, Pose
from frida_bt.types import Trajectory

GRASP_REACH = 0.02
"""How far beside an object's box the pad centre may be and still close on it, metres."""
FINGER_REACH = 0.035
"""How far above an object's top the pad centre may be: the fingers reach below the pads, metres."""


def _trajectory(start: Sequence[float], goal: Sequence[float]) -> Trajectory:
    times = np.array([0.0, 1.0])
    positions = np.array([list(start), list(goal)], dtype=np.float64)
    return Trajectory(times, positions, np.zeros_like(positions))


class FakeMotion:
    """Motion over the fake world; a pose out of reach fails IK_FAILED, one below the table COLLISION."""

    def __init__(self, world: FakeWorld) -> None:
        self.world = world

    def joints(self) -> tuple[float, ...]:
        """Return the commanded joints, rad."""
        return self.world.joints

    def move_joints(self, target: Sequence[float], options: MotionOptions):  # noqa: ANN201
        """Return a job 'moving' to the joint target."""
        def effect(_):  # noqa: ANN001, ANN202
            start, self.world.joints = self.world.joints, tuple(float(v) for v in target)
            self.world.move_tcp(None)
            return _trajectory(start, self.world.joints)
        return self.world.job("move_joints", effect)

    def move_to_pose(self, pose: Pose, options: MotionOptions):  # noqa: ANN201
        """Return a job 'moving' the TCP to ``pose``."""
        def effect(_):  # noqa: ANN001, ANN202
            if float(np.linalg.norm(pose.position)) > PICK_MAX_DISTANCE:
                raise BackendError(FailureKind.PLANNING, Code.IK_FAILED, f"{pose.position} is out of reach")
            if pose.position[2] < TABLE_Z:
                raise BackendError(FailureKind.PLANNING, Code.COLLISION, f"{pose.position} is below the table")
            self.world.move_tcp(pose)
            return _trajectory(self.world.joints, self.world.joints)
        return self.world.job("move_to_pose", effect)

    def guarded_descent(self, speed: float, max_distance: float):  # noqa: ANN201
        """Return a job descending the TCP until it reaches the surface below or ``max_distance``."""
        def effect(_):  # noqa: ANN001, ANN202
            tcp = self.world.tcp
            if tcp is None:
                raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR, "descent from an unknown pose")
            x, y, z = tcp.position
            gap = z - self.world.surface_below(x, y)
            descended, contact = (gap, True) if gap <= max_distance else (max_distance, False)
            self.world.move_tcp(Pose((x, y, z - descended), tcp.orientation, tcp.frame))
            return DescentResult(descended, contact, z - descended if contact else 0.0)
        return self.world.job("guarded_descent", effect)

    def add_objects(self, objects: Sequence[CollisionObject]):  # noqa: ANN201
        """Return a job adding ids to the scene."""
        return self.world.job("add_objects", lambda _: self.world.scene.update(o.id for o in objects))

    def remove_objects(self, ids: Sequence[str] | None, include_attached: bool = False):  # noqa: ANN201
        """Return a job removing ids (all when None) from the scene."""
        def effect(_):  # noqa: ANN001, ANN202
            gone = set(self.world.scene if ids is None else ids)
            self.world.scene -= gone
            if include_attached:
                self.world.attached -= gone if ids is not None else set(self.world.attached)
        return self.world.job("remove_objects", effect)

    def attach(self, object_id: str, link: str = "gripper_grasp_frame"):  # noqa: ANN201
        """Return a job attaching a scene object; an unknown id fails."""
        def effect(_):  # noqa: ANN001, ANN202
            if object_id not in self.world.scene:
                raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"no scene object '{object_id}'")
            self.world.attached.add(object_id)
        return self.world.job("attach", effect)

    def detach(self, object_id: str):  # noqa: ANN201
        """Return a job detaching; what is not attached fails, as in the motion backend."""
        def effect(_):  # noqa: ANN001, ANN202
            if object_id not in self.world.attached:
                raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR, f"'{object_id}' is not attached")
            self.world.attached.discard(object_id)
        return self.world.job("detach", effect)

    def attached(self) -> tuple[str, ...]:
        """Return the ids attached to the gripper, sorted."""
        return tuple(sorted(self.world.attached))

    def clear_octomap(self):  # noqa: ANN201
        """Return a job clearing the (absent) occupancy map."""
        return self.world.job("clear_octomap", lambda _: None)

    def update_octomap(self):  # noqa: ANN201
        """Return a job inserting a (absent) cloud into the occupancy map."""
        return self.world.job("update_octomap", lambda _: None)

    def stop(self) -> None:
        """Stop: nothing moves in the fake."""
        self.world.calls.append("stop")


class FakeGripper:
    """A gripper that grabs the object at the TCP."""

    def __init__(self, world: FakeWorld) -> None:
        self.world = world
        self._state = GripperState(GRIPPER_MAX_OPENING, False, False)

    def open(self):  # noqa: ANN201 - Job[GripperState]
        """Return a job opening fully and releasing what is held."""
        def effect(_):  # noqa: ANN001, ANN202
            self.world.release()
            self._state = GripperState(GRIPPER_MAX_OPENING, False, False)
            return self._state
        return self.world.job("open", effect)

    def close(self):  # noqa: ANN201 - Job[GripperState]
        """Return a job closing: contact and hold when an object is at the TCP ('slip': none)."""
        def effect(outcome):  # noqa: ANN001, ANN202
            target = self._between_fingers()
            if outcome.kind == "slip" or target is None:
                self.world.release()
                self._state = GripperState(0.0, False, True)
            else:
                self.world.grab(target.label)
                self._state = GripperState(target.grip_width(GRIPPER_MAX_OPENING), True, True)
            return self._state
        return self.world.job("close", effect)

    def _between_fingers(self) -> FakeObject | None:
        """Return the object the closing fingers would meet, nearest first."""
        tcp = self.world.tcp
        if tcp is None:
            return None
        x, y, z = tcp.position
        hits = []
        for o in self.world.objects.values():
            (cx, cy, cz), (sx, sy, sz) = o.centroid, o.size
            beside = abs(x - cx) <= sx / 2 + GRASP_REACH and abs(y - cy) <= sy / 2 + GRASP_REACH
            if beside and cz - sz / 2 - GRASP_REACH <= z <= cz + sz / 2 + FINGER_REACH:
                hits.append((abs(x - cx) + abs(y - cy) + abs(z - cz), o.label))
        return self.world.objects[min(hits)[1]] if hits else None

    def state(self) -> GripperState:
        """Return the current state; a scripted 'slip' here drops the object."""
        self.world.calls.append("state")
        if self.world.script.next("state").kind == "slip" and self._state.contact:
            self.world.release()
            self._state = GripperState(0.0, False, True)
        return self._state
