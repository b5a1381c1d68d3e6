"""Purpose-built FRIDA servers that misbehave on request, for the ros2 client's failure tests.

    python stub_servers.py MODE

MODE:
  * ``silent``  - MoveJoints and MoveToPose accept goals and never finish (cancels are accepted);
    DetectionHandler and the scene services take requests and never answer;
  * ``reject``  - the motion actions reject every goal;
  * ``abort``   - the motion actions abort every goal with success -31 (MoveIt's NO_IK_SOLUTION);
  * ``ok``      - the motion actions succeed after 50 ms; /joint_states (joint1..6 at 0.1 rad, the
    gripper entry at 0.04 m) and /clock (100 s + wall time since start) are published at 50 Hz; the
    gripper's set_state answers FRIDA's way (success, no message).

Every event is printed on its own line (``GOAL``, ``CANCEL_REQUESTED``, ``CANCELED``) so the test can
read what the server saw.  ``READY`` is printed once every server exists.  Run by the tests through
``ros_processes`` (loopback environment, hard timeout, ended by pid).
"""

from __future__ import annotations

import sys
import threading
import time

import rclpy
from frida_interfaces.action import MoveJoints, MoveToPose
from frida_interfaces.srv import DetectionHandler, RemoveCollisionObject
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

MODE = sys.argv[1]
STOP = threading.Event()


def say(line: str) -> None:
    print(line, flush=True)


def execute(goal_handle, result_type):
    say("GOAL")
    if MODE == "abort":
        goal_handle.abort()
        return result_type(success=-31)
    if MODE == "ok":
        time.sleep(0.05)
        goal_handle.succeed()
        return result_type(success=1)
    while not STOP.is_set():
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
            say("CANCELED")
            return result_type(success=-7)
        time.sleep(0.01)
    return result_type(success=0)


def on_cancel(_goal_handle):
    say("CANCEL_REQUESTED")
    return CancelResponse.ACCEPT


def gripper(request, response):
    say(f"GRIPPER {'open' if request.data else 'close'}")
    response.success = True
    return response


def never_answer(_request, response):
    say("REQUEST")
    STOP.wait()
    return response


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("stub_servers")
    group = ReentrantCallbackGroup()
    accept = (lambda _g: GoalResponse.REJECT) if MODE == "reject" else (lambda _g: GoalResponse.ACCEPT)
    keep = [ActionServer(node, action, name, lambda gh, a=action: execute(gh, a.Result), goal_callback=accept,
                         cancel_callback=on_cancel, callback_group=group)
            for action, name in ((MoveJoints, "/manipulation/move_joints_action_server"),
                                 (MoveToPose, "/manipulation/move_to_pose_action_server"))]
    if MODE == "silent":
        keep.append(node.create_service(DetectionHandler, "/vision/detection_handler", never_answer,
                                        callback_group=group))
        keep.append(node.create_service(RemoveCollisionObject, "/manipulation/remove_collision_object",
                                        never_answer, callback_group=group))
    if MODE == "ok":
        pub = node.create_publisher(JointState, "/joint_states", 10)
        clock = node.create_publisher(Clock, "/clock", 10)
        names = [f"joint{i}" for i in range(1, 7)] + ["gripper"]
        t0 = time.monotonic()

        def publish() -> None:
            now = 100.0 + time.monotonic() - t0
            clock.publish(Clock(clock=Time(sec=int(now), nanosec=int((now % 1) * 1e9))))
            pub.publish(JointState(name=names, position=[0.1] * 6 + [0.04], effort=[0.0] * 6 + [1.0]))

        node.create_timer(0.02, publish)
        keep.append(node.create_service(SetBool, "/manipulation/gripper/set_state", gripper, callback_group=group))
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    say("READY")
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: BLE001 - rclpy may raise RCLError ("context is not valid") on SIGTERM
        pass
    finally:
        STOP.set()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
