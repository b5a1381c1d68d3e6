"""Motion over FRIDA's motion_planning_server and scene services.

=================  ==============================================  =========================
Protocol call      endpoint                                        type
=================  ==============================================  =========================
move_joints        /manipulation/move_joints_action_server         MoveJoints (action)
move_to_pose       /manipulation/move_to_pose_action_server        MoveToPose (action)
guarded_descent    /frida_bt/guarded_descent (extension)           std_srvs/Trigger
add_objects        /manipulation/add_collision_objects             AddCollisionObjects
remove_objects     /manipulation/remove_collision_object           RemoveCollisionObject
attach / detach    /manipulation/attach_collision_object           AttachCollisionObject
clear_octomap      /clear_octomap                                  std_srvs/Empty (MoveIt's)
update_octomap     /frida_bt/update_octomap (extension)            std_srvs/Trigger
stop               cancels every open goal; /frida_bt/stop         std_srvs/Trigger
joints             /joint_states                                   sensor_msgs/JointState
=================  ==============================================  =========================

MoveToPose/MoveJoints carry velocity, acceleration, planning time and
attempts, tolerances, planner_id (``cartesian`` for a straight line) and
target_link.  What MotionOptions has beyond FRIDA's fields (allowed contacts,
min_fraction, max_tilt) is set as parameters of the frida_bt motion-options
node right before the goal, and only when they changed since the last goal.
Against FRIDA's own servers (``extensions=False``) those are not sent and the
extension calls fail with BACKEND_UNAVAILABLE.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from frida_interfaces.action import MoveJoints, MoveToPose
from frida_interfaces.srv import AddCollisionObjects, AttachCollisionObject, RemoveCollisionObject
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from std_srvs.srv import Empty, Trigger

from frida_bt.backends.base import Job
from frida_bt.backends.jobs import ChainJob, JobBase, done
from frida_bt.backends.ros2 import convert
from frida_bt.backends.ros2.calls import Caller
from frida_bt.backends.ros2.joints import JointStates
from frida_bt.constants import (
    ADD_COLLISION_OBJECT_SERVICE,
    ATTACH_COLLISION_OBJECT_SERVICE,
    CLEAR_OCTOMAP_SERVICE,
    FRIDA_BT_GUARDED_DESCENT_SERVICE,
    FRIDA_BT_MOTION_OPTIONS_NODE,
    FRIDA_BT_STOP_SERVICE,
    FRIDA_BT_UPDATE_OCTOMAP_SERVICE,
    JOINT_NAMES,
    MOVE_JOINTS_ACTION_SERVER,
    MOVE_TO_POSE_ACTION_SERVER,
    REMOVE_COLLISION_OBJECT_SERVICE,
)
from frida_bt.errors import BackendError
from frida_bt.types import (
    Code,
    CollisionObject,
    DescentResult,
    FailureKind,
    MotionOptions,
    Pose,
    Trajectory,
)

STOP_WAIT_S = 1.0
"""How long stop() waits for the server's stop answer, seconds: stop runs when a run ends, and a
server that is gone must not hold the run's result back."""
EEF_CONTACT_LINKS = ("link_eef", "link_6", "gripper", "left_finger", "right_finger")
"""The links an attached object may touch (FRIDA's manipulation_constants.EEF_CONTACT_LINKS, which its
pick and place servers send with every attach): the fingers hold it, the palm may brush it."""


def _parameter(name: str, value: Any) -> Parameter:
    if isinstance(value, tuple):
        v = ParameterValue(type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=list(value))
    else:
        v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
    return Parameter(name=name, value=v)


def _executed(what: str, detail: Callable[[], str]) -> Callable[[Any], Trajectory]:
    """The answer of a motion goal: an empty Trajectory on success, its coded failure otherwise."""

    def answer(result: Any) -> Trajectory:
        failure = convert.motion_failure(int(result.success), what, detail())
        if failure is not None:
            raise BackendError(failure.kind, failure.code, failure.message)
        return Trajectory(np.zeros(0), np.zeros((0, 6)), np.zeros((0, 6)))

    return answer


def _succeeded(what: str) -> Callable[[Any], None]:
    def answer(response: Any) -> None:
        if not response.success:
            raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR, f"{what}: the server answered success=false")

    return answer


class RosMotion:
    """Motion over FRIDA's motion_planning_server and the planning-scene services."""

    def __init__(self, caller: Caller, joints: JointStates, extensions: bool = True) -> None:
        self.caller = caller
        self.joint_states = joints
        self.extensions = extensions
        self._sent_extras: dict[str, Any] | None = None
        # What this client attached and the server confirmed, less what it detached or removed since:
        # FRIDA's scene services report no attached objects (GetCollisionObjects lists ids and poses).
        self._attached: set[str] = set()
        # Made now, so that the stop service is discovered long before a run ends and needs it.
        self._stop = caller.node.service(Trigger, FRIDA_BT_STOP_SERVICE) if extensions else None

    # ------------------------------------------------------------------ joints and moves
    def joints(self) -> tuple[float, ...]:
        """Return the measured joint1..joint6 from /joint_states (waits for the first message)."""
        return self.joint_states.arm(self.caller.deadlines.discovery)

    def move_joints(self, target: Sequence[float], options: MotionOptions) -> Job[Trajectory]:
        """Send a MoveJoints goal (after the options FRIDA has no field for)."""
        goal = MoveJoints.Goal(joint_positions=[float(v) for v in target], joint_names=list(JOINT_NAMES),
                               velocity=convert.to_wire(options.velocity),
                               acceleration=convert.to_wire(options.acceleration),
                               planning_time=convert.to_wire(options.planning_time),
                               planning_attempts=int(convert.to_wire(options.planning_attempts)),
                               planner_id=options.planner_id,
                               apply_constraint=False)
        return self._with_extras("move_joints", options,
                                 lambda: self._goal("move_joints", MoveJoints, MOVE_JOINTS_ACTION_SERVER, goal))

    def move_to_pose(self, pose: Pose, options: MotionOptions) -> Job[Trajectory]:
        """Send a MoveToPose goal of ``options.target_link`` (planner_id 'cartesian': a straight line)."""
        goal = MoveToPose.Goal(pose=convert.pose_to_msg(pose), velocity=convert.to_wire(options.velocity),
                               acceleration=convert.to_wire(options.acceleration),
                               planning_time=convert.to_wire(options.planning_time),
                               planning_attempts=int(convert.to_wire(options.planning_attempts)),
                               tolerance_position=convert.to_wire(options.tolerance_position),
                               tolerance_orientation=convert.to_wire(options.tolerance_orientation),
                               planner_id=options.planner_id, target_link=options.target_link,
                               apply_constraint=False)
        return self._with_extras("move_to_pose", options,
                                 lambda: self._goal("move_to_pose", MoveToPose, MOVE_TO_POSE_ACTION_SERVER, goal))

    def _goal(self, name: str, action: Any, endpoint: str, goal: Any) -> JobBase[Trajectory]:
        job: Any = None
        job = self.caller.goal(name, action, endpoint, goal, _executed(name, lambda: job.feedback if job else ""),
                               deadline=self.caller.deadlines.motion)
        return job  # type: ignore[no-any-return]

    def _with_extras(self, name: str, options: MotionOptions, start: Callable[[], Job[Any]]) -> Job[Any]:
        """Run ``start`` after setting the options FRIDA's goals lack, when they changed."""
        extras = {"allowed_contacts": tuple(options.allowed_contacts), "min_fraction": options.min_fraction,
                  "max_tilt": convert.to_wire(options.max_tilt)}
        if not self.extensions or extras == self._sent_extras:
            return start()

        def remember() -> None:
            self._sent_extras = extras

        self._sent_extras = None  # unknown until the server says it took them
        return ChainJob(name, [lambda: self._set_parameters(f"{name} options", extras, remember), start])

    def _set_parameters(self, name: str, values: dict[str, Any], on_ok: Callable[[], None] = lambda: None) -> Job[None]:
        """Set parameters of the frida_bt motion-options node; a refused one fails the job."""
        request = SetParameters.Request(parameters=[_parameter(k, v) for k, v in values.items()])

        def answer(response: Any) -> None:
            refused = [f"{p.name}: {r.reason}" for p, r in zip(request.parameters, response.results, strict=False)
                       if not r.successful]
            if refused or len(response.results) != len(request.parameters):
                raise BackendError(FailureKind.EXECUTION, Code.BACKEND_ERROR,
                                   f"{name} refused ({'; '.join(refused) or 'no answer per parameter'})")
            on_ok()

        return self.caller.call(name, SetParameters, f"{FRIDA_BT_MOTION_OPTIONS_NODE}/set_parameters",
                                request, answer, deadline=self.caller.deadlines.quick)

    def guarded_descent(self, speed: float, max_distance: float) -> Job[DescentResult]:
        """Descend at ``speed`` until contact or ``max_distance`` (frida_bt's descent service)."""

        def answer(response: Any) -> DescentResult:
            if not response.success:
                f = convert.failure_from_message(response.message, FailureKind.EXECUTION, Code.BACKEND_ERROR,
                                                 "guarded_descent")
                raise BackendError(f.kind, f.code, f.message)
            return convert.descent_from_json(response.message)

        values = {"descent_speed": speed, "descent_max_distance": max_distance}
        return ChainJob("guarded_descent", [
            lambda: self._set_parameters("guarded_descent options", values),
            lambda: self.caller.call("guarded_descent", Trigger, FRIDA_BT_GUARDED_DESCENT_SERVICE, Trigger.Request(),
                                     answer, deadline=self.caller.deadlines.motion, on_cancel=self.stop)])

    # ------------------------------------------------------------------ the planning scene
    def add_objects(self, objects: Sequence[CollisionObject]) -> Job[None]:
        """Add (or replace by id) collision objects."""
        request = AddCollisionObjects.Request(collision_objects=[convert.collision_object_to_msg(o) for o in objects])
        return self._scene("add_objects", AddCollisionObjects, ADD_COLLISION_OBJECT_SERVICE, request)

    def remove_objects(self, ids: Sequence[str] | None, include_attached: bool = False) -> Job[None]:
        """Remove the named objects (one call each), or all (FRIDA's id 'all') when ``ids`` is None."""
        names = ["all"] if ids is None else list(ids)
        if not names:
            return done("remove_objects", None)
        return ChainJob("remove_objects", [
            (lambda n=n: self._scene(f"remove {n}", RemoveCollisionObject, REMOVE_COLLISION_OBJECT_SERVICE,
                                     RemoveCollisionObject.Request(id=n, include_attached=include_attached),
                                     then=lambda n=n: self._forget(n) if include_attached else None))
            for n in names])

    def attach(self, object_id: str, link: str = "gripper_grasp_frame") -> Job[None]:
        """Attach a scene object to ``link``; it may touch the hand's links (FRIDA's touch links)."""
        request = AttachCollisionObject.Request(id=object_id, attached_link=link, touch_links=list(EEF_CONTACT_LINKS),
                                                detach=False)
        return self._scene(f"attach {object_id}", AttachCollisionObject, ATTACH_COLLISION_OBJECT_SERVICE, request,
                           then=lambda: self._attached.add(object_id))

    def detach(self, object_id: str) -> Job[None]:
        """Detach an attached object, leaving it in the scene."""
        request = AttachCollisionObject.Request(id=object_id, attached_link="", touch_links=[], detach=True)
        return self._scene(f"detach {object_id}", AttachCollisionObject, ATTACH_COLLISION_OBJECT_SERVICE, request,
                           then=lambda: self._attached.discard(object_id))

    def attached(self) -> tuple[str, ...]:
        """The objects this client attached (confirmed by the server) and has not detached or removed since."""
        return tuple(sorted(self._attached))

    def _forget(self, object_id: str) -> None:
        self._attached = set() if object_id == "all" else self._attached - {object_id}

    def _scene(self, name: str, srv: Any, endpoint: str, request: Any,
               then: Callable[[], None] | None = None) -> Job[None]:
        confirmed = _succeeded(name)

        def answer(response: Any) -> None:
            confirmed(response)
            if then is not None:
                then()

        return self.caller.call(name, srv, endpoint, request, answer, deadline=self.caller.deadlines.quick)

    def clear_octomap(self) -> Job[None]:
        """Empty the occupancy map (MoveIt's /clear_octomap)."""
        return self.caller.call("clear_octomap", Empty, CLEAR_OCTOMAP_SERVICE, Empty.Request(), lambda r: None,
                                deadline=self.caller.deadlines.quick)

    def update_octomap(self) -> Job[None]:
        """Insert the current camera cloud into the occupancy map (frida_bt extension)."""
        return self.caller.call("update_octomap", Trigger, FRIDA_BT_UPDATE_OCTOMAP_SERVICE, Trigger.Request(),
                                _succeeded("update_octomap"), deadline=self.caller.deadlines.perception)

    # ------------------------------------------------------------------ safety
    def stop(self) -> None:
        """Stop the arm: cancel every open goal, then ask the stop service (briefly; never hangs)."""
        if self.caller.node.closed:
            return
        self.caller.cancel_goals()
        client = self._stop
        if client is None or not client.service_is_ready():
            return
        future = client.call_async(Trigger.Request())
        deadline = time.monotonic() + STOP_WAIT_S
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.005)
        if not future.done():
            client.remove_pending_request(future)
