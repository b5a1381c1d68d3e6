"""``frida-bt serve sim``: the simulated FRIDA behind FRIDA's own lower-level endpoints.

One process, one context, one node (``frida_bt_sim``) serving what
motion_planning_server, perception_3d, gpd_service, heatmapPlace_Server,
flat_grasp_estimator and the vision DetectionHandler serve on the robot, over
the sim backends (:func:`~frida_bt.backends.sim.bundle.make_sim_backends`),
plus ``/joint_states``, ``/clock`` (sim time) and the frida_bt extensions
under ``/frida_bt/...`` (the oracle, a reset, the guarded descent, the
gripper's state).  The physics runs on its own thread
(:mod:`frida_bt.serve.simloop` states the stepping rule); every callback hands
its request to that thread and waits for the answer.

A request that faults answers in FRIDA's failure shape (``success`` false, or
``int32 success`` <= 0 with the MoveIt code of the failure, see
:mod:`frida_bt.backends.ros2.convert`) and logs the frida_bt failure code;
the node itself never dies of a request.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from typing import Any

from frida_bt import constants as C
from frida_bt.backends.bundle import Backends
from frida_bt.serve.servant import SimServant
from frida_bt.serve.simloop import SimLoop, StepInfo, Task
from frida_bt.types import Code, Failure, FailureKind, MotionOptions

log = logging.getLogger("frida_bt.serve.sim")

NODE_NAME = "frida_bt_sim"
SERVICE_TIMEOUT = 60.0
"""Longest a service waits for the sim thread's answer, seconds (a grasp search takes ~0.3 s)."""
MOTION_TIMEOUT = 300.0
"""Longest a motion goal runs before it is canceled and answered TIMEOUT, wall seconds."""
GRASPS_SELECTED = 15
"""Grasps a GraspDetection answer carries, best first (FRIDA's GPD cfg: num_selected 15)."""
FEEDBACK_PERIOD = 0.25
"""Wall seconds between motion goals' feedback messages."""


class SimNode:
    """The serve-sim node: FRIDA's endpoints and the frida_bt extensions over a :class:`SimLoop`."""

    def __init__(self, process: Any, scene: str, seed: int, realtime: bool = False) -> None:
        from rclpy.callback_groups import ReentrantCallbackGroup

        self.scene, self.seed = scene, seed
        self.node = process.node(NODE_NAME)
        self.node.declare_parameter("scene", scene)
        self.node.declare_parameter("seed", seed)
        self.options = _options_node(process)
        self._epoch = 0.0  # sim time before the last reset: /clock = this + world time, never backwards
        self.group = ReentrantCallbackGroup()
        self._publishers()
        self.loop = SimLoop(self._build, realtime=realtime, on_step=self._on_step)
        self.servant = SimServant(self.loop)
        self._actions: list[Any] = []
        self._services()

    # ------------------------------------------------------------------ life

    def _build(self) -> Backends:
        from frida_bt.backends.sim.bundle import make_sim_backends

        return make_sim_backends(seed=self.seed, scene=self.scene)

    def start(self) -> None:
        """Build the world (on the sim thread) and start stepping it."""
        self.loop.start()
        log.info("serve sim: scene %s seed %d", self.scene, self.seed)

    def stop(self) -> None:
        """Stop the arm and the sim thread."""
        self.loop.stop()

    # ------------------------------------------------------------------ publishers

    def _publishers(self) -> None:
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        from frida_interfaces.msg import GripperGraspState

        # reliable: it serves reliable and best-effort subscribers alike (use_sim_time nodes ask for either)
        self._clock = self.node.create_publisher(Clock, C.CLOCK_TOPIC, 10)
        self._joints = self.node.create_publisher(JointState, C.JOINT_STATES_TOPIC, 10)
        self._grasp = self.node.create_publisher(GripperGraspState, C.GRIPPER_GRASP_STATE_TOPIC, 10)
        self._msgs = (Clock, JointState, GripperGraspState)

    def _on_step(self, info: StepInfo) -> None:
        """On the sim thread after each step: /clock, /joint_states and the grasp bit."""
        Clock, JointState, GripperGraspState = self._msgs
        stamp = _stamp(self._epoch + info.now)
        clock = Clock()
        clock.clock = stamp
        self._clock.publish(clock)
        gripper = self.loop.backends.gripper
        state = gripper.state()
        joints = JointState()
        joints.header.stamp = stamp
        joints.name = [*C.JOINT_NAMES, C.GRIPPER_JOINT_NAME]
        joints.position = [*info.joints, float(state.width)]
        joints.velocity = [*info.velocities, 0.0]
        joints.effort = [*info.efforts, 1.0 if state.contact else 0.0]
        self._joints.publish(joints)
        self._grasp.publish(GripperGraspState(object_detected=bool(state.contact)))

    # ------------------------------------------------------------------ endpoints

    def _services(self) -> None:
        from std_srvs.srv import Empty, SetBool, Trigger

        from frida_interfaces.action import MoveJoints, MoveToPose
        from frida_interfaces.srv import (
            AddCollisionObjects,
            AttachCollisionObject,
            DetectionHandler,
            EstimateFlatGrasp,
            FixedDistanceMove,
            GetCollisionObjects,
            GraspDetection,
            HeatmapPlace,
            PickPerceptionService,
            PlacePerceptionService,
            RemoveCollisionObject,
        )

        self._action(MoveToPose, C.MOVE_TO_POSE_ACTION_SERVER, self._move_to_pose)
        self._action(MoveJoints, C.MOVE_JOINTS_ACTION_SERVER, self._move_joints)
        table: list[tuple[Any, str, Callable[[Any, Any], Any]]] = [
            (SetBool, C.GRIPPER_SET_STATE_SERVICE, self._gripper),
            (DetectionHandler, C.DETECTION_HANDLER_SERVICE, self._detect),
            (PickPerceptionService, C.PICK_PERCEPTION_SERVICE, self._pick_perception),
            (PlacePerceptionService, C.PLACE_PERCEPTION_SERVICE, self._place_perception),
            (GraspDetection, C.GRASP_DETECTION_SERVICE, self._grasps),
            (HeatmapPlace, C.HEATMAP_PLACE_SERVICE, self._heatmap),
            (EstimateFlatGrasp, C.ESTIMATE_FLAT_GRASP_SERVICE, self._flat_grasp),
            (AddCollisionObjects, C.ADD_COLLISION_OBJECT_SERVICE, self._add_objects),
            (RemoveCollisionObject, C.REMOVE_COLLISION_OBJECT_SERVICE, self._remove_objects),
            (AttachCollisionObject, C.ATTACH_COLLISION_OBJECT_SERVICE, self._attach),
            (GetCollisionObjects, C.GET_COLLISION_OBJECTS_SERVICE, self._get_objects),
            (Empty, C.CLEAR_OCTOMAP_SERVICE, self._clear_octomap),
            (FixedDistanceMove, C.FIXED_DISTANCE_MOVE_SERVICE, self._fixed_distance),
            (Trigger, C.FRIDA_BT_UPDATE_OCTOMAP_SERVICE, self._update_octomap),
            (Trigger, C.FRIDA_BT_GUARDED_DESCENT_SERVICE, self._guarded_descent),
            (Trigger, C.FRIDA_BT_STOP_SERVICE, self._stop),
            (Trigger, C.FRIDA_BT_ORACLE_SERVICE, self._oracle),
            (Trigger, C.FRIDA_BT_RESET_SERVICE, self._reset),
        ]
        for srv_type, name, handler in table:
            self.node.create_service(srv_type, name, self._guarded(name, handler), callback_group=self.group)

    def _action(self, action_type: Any, name: str, run: Callable[[Any], Task]) -> None:
        from rclpy.action import ActionServer, CancelResponse, GoalResponse

        self._actions.append(ActionServer(
            self.node, action_type, name, execute_callback=lambda gh: self._execute(gh, action_type, name, run),
            goal_callback=lambda _goal: GoalResponse.ACCEPT, cancel_callback=lambda _gh: CancelResponse.ACCEPT,
            callback_group=self.group))

    def _guarded(self, name: str, handler: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
        """Wrap a service handler: a fault answers FRIDA's failure shape and is logged, never raised."""
        def callback(request: Any, response: Any) -> Any:
            try:
                return handler(request, response)
            except Exception as e:  # noqa: BLE001 - a served call must not take the node down
                failure = getattr(e, "failure", None) or Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR,
                                                                 f"{type(e).__name__}: {e}")
                log.error("%s: %s %s", name, failure.code, failure.message)
                return _failure_shape(response, failure)
        return callback

    # ------------------------------------------------------------------ actions

    def _execute(self, goal_handle: Any, action_type: Any, name: str, run: Callable[[Any], Task]) -> Any:
        from frida_bt.backends.ros2 import convert

        result = action_type.Result()
        try:
            task = run(goal_handle.request)
        except Exception as e:  # noqa: BLE001 - a bad goal (a frame without TF) fails the goal
            failure = getattr(e, "failure", None) or Failure(FailureKind.PLANNING, Code.BACKEND_ERROR, str(e))
            log.error("%s: %s %s", name, failure.code, failure.message)
            result.success = convert.motion_success(failure)
            goal_handle.publish_feedback(action_type.Feedback(execution_state=convert.failure_message(failure)))
            goal_handle.abort()
            return result
        feedback = action_type.Feedback()
        waited = 0.0
        while not task.wait(FEEDBACK_PERIOD):
            waited += FEEDBACK_PERIOD
            if goal_handle.is_cancel_requested or not goal_handle.is_active:
                task.cancel()
            elif waited > MOTION_TIMEOUT:
                task.cancel()
            else:
                feedback.execution_state = "running"
                goal_handle.publish_feedback(feedback)
        failure = task.failure
        if failure is not None and waited > MOTION_TIMEOUT:
            failure = Failure(FailureKind.TIMEOUT, Code.TIMEOUT, f"{name}: no result within {MOTION_TIMEOUT:g} s")
        result.success = convert.motion_success(failure)
        if task.ok:
            goal_handle.succeed()
        elif goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            log.error("%s: %s %s", name, failure.code, failure.message)
            feedback.execution_state = convert.failure_message(failure)  # the client's failure detail
            goal_handle.publish_feedback(feedback)
            goal_handle.abort()
        return result

    def _move_to_pose(self, goal: Any) -> Task:
        from frida_bt.backends.ros2 import convert

        wire = convert.from_wire
        attempts = wire(goal.planning_attempts)
        options = MotionOptions(
            velocity=wire(goal.velocity), acceleration=wire(goal.acceleration),
            planning_time=wire(goal.planning_time), planning_attempts=None if attempts is None else int(attempts),
            tolerance_position=wire(goal.tolerance_position), tolerance_orientation=wire(goal.tolerance_orientation),
            planner_id=goal.planner_id, target_link=goal.target_link or "gripper_grasp_frame",
            **self._extras())
        return self.servant.move_to_pose(convert.pose_from_msg(goal.pose), options)

    def _move_joints(self, goal: Any) -> Task:
        from frida_bt.backends.ros2 import convert

        order = list(goal.joint_names) or list(C.JOINT_NAMES)
        if sorted(order) != sorted(C.JOINT_NAMES) or len(goal.joint_positions) != len(order):
            raise ValueError(f"move_joints needs joint1..joint6 (got names {order}, "
                             f"{len(goal.joint_positions)} positions)")
        by_name = dict(zip(order, goal.joint_positions, strict=True))
        target = [float(by_name[n]) for n in C.JOINT_NAMES]
        wire = convert.from_wire
        attempts = wire(goal.planning_attempts)
        options = MotionOptions(velocity=wire(goal.velocity), acceleration=wire(goal.acceleration),
                                planning_time=wire(goal.planning_time),
                                planning_attempts=None if attempts is None else int(attempts),
                                planner_id=goal.planner_id, **self._extras())
        return self.servant.move_joints(target, options)

    def _extras(self) -> dict[str, Any]:
        """The MotionOptions FRIDA's goals have no field for, from the motion-options node's parameters."""
        from frida_bt.backends.ros2 import convert

        get = self.options.get_parameter
        contacts = tuple(c for c in (get("allowed_contacts").value or ()) if c)
        return {"allowed_contacts": contacts, "min_fraction": float(get("min_fraction").value),
                "max_tilt": convert.from_wire(float(get("max_tilt").value))}

    # ------------------------------------------------------------------ services

    def _wait(self, task: Task, timeout: float = SERVICE_TIMEOUT) -> Task:
        if not task.wait(timeout):
            task.cancel()
            task.wait(5.0)
            raise _Failed(Failure(FailureKind.TIMEOUT, Code.TIMEOUT, f"{task.name}: no answer in {timeout:g} s"))
        if not task.ok:
            raise _Failed(task.failure)
        return task

    def _gripper(self, request: Any, response: Any) -> Any:
        state = self._wait(self.servant.gripper(bool(request.data))).value
        response.success = True
        response.message = json.dumps({"width": state.width, "contact": state.contact, "closed": state.closed})
        return response

    def _detect(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        labels = [request.label] if request.label else list(request.labels)
        for label in labels:
            task = self.servant.detect(label)
            if task.wait(SERVICE_TIMEOUT) and task.ok:
                response.detection_array.detections.append(convert.detection_to_msg(task.value))
            elif task.failure is not None:
                log.info("%s: %s %s", C.DETECTION_HANDLER_SERVICE, task.failure.code, task.failure.message)
        response.success = bool(response.detection_array.detections)
        return response

    def _pick_perception(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        cluster = self._wait(self.servant.pick_cloud(convert.point_from_msg(request.point),
                                                     add_objects=bool(request.add_collision_objects))).value
        response.cluster_result = convert.cloud_to_msg(cluster.points)
        return response

    def _place_perception(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        plane = self._wait(self.servant.place_cloud(convert.place_request_from_msg(request.place_params))).value
        response.cluster_result = convert.cloud_to_msg(plane.points)
        return response

    def _grasps(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        points = convert.cloud_from_msg(request.input_cloud)
        grasps = self._wait(self.servant.grasps(points, request.cfg_path, GRASPS_SELECTED)).value
        response.grasp_poses, response.grasp_scores = convert.grasps_to_msg(grasps)
        response.success = bool(grasps)
        response.message = json.dumps({"widths": [float(g.width) for g in grasps]})
        return response

    def _heatmap(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        points = convert.cloud_from_msg(request.pointcloud)
        place = convert.place_request_from_heatmap(request)
        found = self._wait(self.servant.place_points(points, place, 1)).value
        response.place_point = convert.point_to_msg(found[0])
        response.success = True
        return response

    def _flat_grasp(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        task = self.servant.flat_grasp(request.object_name, int(request.num_samples))
        if not task.wait(SERVICE_TIMEOUT):
            task.cancel()
            raise _Failed(Failure(FailureKind.TIMEOUT, Code.TIMEOUT, "flat grasp: no answer"))
        if not task.ok:
            raise _Failed(task.failure)
        response.pose = convert.pose_to_msg(task.value)
        response.success = True
        response.samples_collected = int(request.num_samples) if request.num_samples > 0 else C.FLAT_GRASP_SAMPLES
        return response

    def _add_objects(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        objects = [convert.collision_object_from_msg(m) for m in request.collision_objects]
        self._wait(self.servant.add_objects(objects))
        response.success = True
        return response

    def _remove_objects(self, request: Any, response: Any) -> Any:
        ids = None if request.id in ("", "all") else [request.id]
        self._wait(self.servant.scene("remove_objects", ids, bool(request.include_attached)))
        response.success = True
        return response

    def _attach(self, request: Any, response: Any) -> Any:
        if request.detach:
            self._wait(self.servant.scene("detach", request.id))
        else:
            self._wait(self.servant.scene("attach", request.id, request.attached_link or "gripper_grasp_frame"))
        response.success = True
        return response

    def _get_objects(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        objects = self._wait(self.servant.scene_objects()).value
        response.collision_objects = [convert.collision_object_to_msg(obj) for obj, _attached in objects]
        response.success = True
        return response

    def _clear_octomap(self, request: Any, response: Any) -> Any:
        task = self.servant.scene("clear_octomap")
        if not task.wait(SERVICE_TIMEOUT) or not task.ok:
            log.error("%s: %s", C.CLEAR_OCTOMAP_SERVICE, task.failure)
        return response

    def _fixed_distance(self, request: Any, response: Any) -> Any:
        self._wait(self.servant.fixed_distance_move(float(request.distance), bool(request.descend)), MOTION_TIMEOUT)
        response.success = True
        return response

    def _update_octomap(self, request: Any, response: Any) -> Any:
        self._wait(self.servant.scene("update_octomap"))
        response.success = True
        return response

    def _guarded_descent(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        speed = float(self.options.get_parameter("descent_speed").value)
        distance = float(self.options.get_parameter("descent_max_distance").value)
        result = self._wait(self.servant.guarded_descent(speed, distance), MOTION_TIMEOUT).value
        response.success = True
        response.message = convert.descent_to_json(result)
        return response

    def _stop(self, request: Any, response: Any) -> Any:
        self._wait(self.loop.submit("stop", self.loop.stop_all))
        response.success = True
        return response

    def _oracle(self, request: Any, response: Any) -> Any:
        from frida_bt.result import jsonable

        oracle = self._wait(self.servant.oracle()).value
        response.success = True
        response.message = json.dumps(jsonable(oracle))
        return response

    def _reset(self, request: Any, response: Any) -> Any:
        from frida_bt.backends.sim.bundle import make_sim_backends

        scene = str(self.node.get_parameter("scene").value)
        seed = int(self.node.get_parameter("seed").value)

        def rebuild() -> None:
            self._epoch += float(self.loop.world.now)  # a reset starts the world at 0, not ROS time
            self.loop.reset(lambda: make_sim_backends(seed=seed, scene=scene))
            self.servant.forget()
            self.scene, self.seed = scene, seed

        self._wait(self.loop.submit("reset", rebuild), SERVICE_TIMEOUT)
        response.success = True
        response.message = json.dumps({"scene": scene, "seed": seed})
        log.info("reset to scene %s seed %d", scene, seed)
        return response


class _Failed(Exception):
    def __init__(self, failure: Failure | None) -> None:
        self.failure = failure or Failure(FailureKind.EXECUTION, Code.BACKEND_ERROR, "failed")
        super().__init__(self.failure.message)


def _failure_shape(response: Any, failure: Failure) -> Any:
    """FRIDA's failure answer: ``success`` false (or 0), the code in ``message`` where there is one."""
    from frida_bt.backends.ros2 import convert

    if hasattr(response, "success"):
        response.success = False if isinstance(response.success, bool) else 0
    if hasattr(response, "message"):
        response.message = convert.failure_message(failure)
    return response


MOTION_OPTIONS = {"allowed_contacts": [""], "min_fraction": 0.95, "max_tilt": 0.0,
                  "descent_speed": C.GUARDED_DESCENT_SPEED, "descent_max_distance": 0.10}
"""The motion-options node's parameters and their defaults (MotionOptions' own; '' is no contact)."""


def _options_node(process: Any) -> Any:
    """The frida_bt motion-options node (constants.FRIDA_BT_MOTION_OPTIONS_NODE) with its parameters."""
    namespace, _, name = C.FRIDA_BT_MOTION_OPTIONS_NODE.rpartition("/")
    node = process.node(name, namespace=namespace or "/")
    for key, default in MOTION_OPTIONS.items():
        node.declare_parameter(key, default)
    return node


def _stamp(now: float) -> Any:
    from builtin_interfaces.msg import Time

    sec = int(now)
    return Time(sec=sec, nanosec=int(round((now - sec) * 1e9)) % 1_000_000_000)


def serve(scene: str = "default", seed: int = 0, realtime: bool = False) -> int:
    """Run ``serve sim`` until SIGINT/SIGTERM; return the exit code."""
    from frida_bt.serve.ros import RosProcess

    process = RosProcess("serve_sim")
    node = SimNode(process, scene, seed, realtime)
    node.start()
    print(f"serve sim: ready (scene {scene}, seed {seed})", flush=True)
    process.run(on_stop=node.stop)
    return 0
