"""Planning-scene edits of the Motion backend: objects, attach/detach, the occupancy map.

A mixin of :class:`~frida_bt.backends.motion.planner.PlannedMotion` (the edits
are one concern of that backend, planning and execution another): it needs
``scene`` (a :class:`PlanningScene`), ``driver`` (the arm's joints, for the
wrist pose an attach is relative to), ``model`` and ``frames`` (a camera, or None).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from frida_bt.backends.base import Job, TaskEvents
from frida_bt.backends.jobs import COMPUTE, ComputeJob, StepJob, done, failed
from frida_bt.backends.motion.scene import PlanningScene
from frida_bt.errors import BackendError
from frida_bt.types import Code, CollisionObject, FailureKind


class SceneEdits:
    """Scene edits that apply at once, or after a running compute Job (see :func:`_scene_edit`)."""

    scene: PlanningScene
    driver: Any
    model: Any
    frames: Any
    events: TaskEvents | None

    def add_objects(self, objects: Sequence[CollisionObject]) -> Job[None]:
        """Add or replace collision objects by id."""
        def add() -> None:
            try:
                self.scene.add(objects)
            except ValueError as e:
                raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR, str(e)) from e

        return _scene_edit("add_objects", add)

    def remove_objects(self, ids: Sequence[str] | None, include_attached: bool = False) -> Job[None]:
        """Remove the named objects (all when None)."""
        def remove() -> None:
            leaving = set(self.scene.attached) if include_attached else set()
            if ids is not None:
                leaving &= set(ids)
            self.scene.remove(ids, include_attached)
            if self.events is not None:  # an attached object removed is no longer carried
                for object_id in sorted(leaving):
                    self.events.detached(object_id)

        return _scene_edit("remove_objects", remove)

    def attach(self, object_id: str, link: str = "gripper_grasp_frame") -> Job[None]:
        """Carry a scene object with the wrist from now on (it must be in the scene)."""
        def attach() -> None:
            if object_id not in self.scene.objects:
                raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR,
                                   f"cannot attach '{object_id}': not in the planning scene (known: "
                                   f"{', '.join(sorted(self.scene.objects)) or 'none'})")
            self.scene.attach(object_id, self._wrist())
            if self.events is not None:
                self.events.attached(object_id)

        return _scene_edit("attach", attach)

    def detach(self, object_id: str) -> Job[None]:
        """Leave an attached object in the scene where it is now."""
        def detach() -> None:
            if object_id not in self.scene.attached:
                raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR, f"'{object_id}' is not attached")
            self.scene.detach(object_id, self._wrist())
            if self.events is not None:
                self.events.detached(object_id)

        return _scene_edit("detach", detach)

    def attached(self) -> tuple[str, ...]:
        """Ids of the objects attached to the wrist, sorted."""
        return tuple(sorted(self.scene.attached))

    def clear_octomap(self) -> Job[None]:
        """Empty the occupancy map."""
        return _scene_edit("clear_octomap", self.scene.octomap.clear)

    def update_octomap(self) -> Job[None]:
        """Insert the camera's current cloud, minus the known objects, into the occupancy map."""
        if self.frames is None:
            return failed("update_octomap", FailureKind.PRECONDITION, Code.BACKEND_ERROR,
                          "update_octomap needs a camera: build PlannedMotion with frames=<FrameSource>")
        frames = self.frames

        def insert() -> None:  # in the compute worker, after any plan started before it (one thread, in order)
            points = frames.point_cloud(frames.capture())
            self.scene.octomap.insert(np.asarray(points, dtype=float), self.scene.carve_boxes())

        return ComputeJob("update_octomap", insert)

    def _wrist(self) -> np.ndarray:
        """link_base <- joint 6 at the measured joints."""
        placements = self.model.fk_batch(np.asarray(self.driver.joints(), dtype=float)[None])
        return placements[0, 5]


def _scene_edit(name: str, apply: Callable[[], None]) -> Job[None]:
    """Apply a scene edit now, or, while a compute Job may be reading the scene, on the first poll after it.

    The planning scene and the collision checker built from it are read by plans and grasp reach
    checks in the compute worker; editing them from the tick thread mid-plan would let one plan see
    two scenes.  ``apply`` raises BackendError for a refused edit.
    """
    def step() -> object:
        if COMPUTE.busy():
            return StepJob.PENDING
        apply()
        return None

    if COMPUTE.busy():
        return StepJob(name, step)
    try:
        apply()
    except BackendError as e:
        return failed(name, e.failure.kind, e.failure.code, e.failure.message)
    return done(name, None)
