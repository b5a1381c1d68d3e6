"""A stand-in for FRIDA's task_manager: sends ManipulationAction goals as manipulation_tasks.py does.

Only rclpy and frida_interfaces, so it talks to ``frida-bt serve manipulation`` exactly as FRIDA's
own client would: ``send_goal_async``, ``spin_until_future_complete`` with a timeout, then
``get_result_async`` and ``if result.success:``.  One JSON line per goal on stdout:

    python serve_task_manager.py pick:bottle oracle place oracle [--cancel-on TEXT] [--result-timeout S]

``oracle`` reads serve sim's ground truth between goals (std_srvs/Trigger at /frida_bt/sim/oracle,
milliseconds, so the robot does not idle with the object in hand while a checker starts).

``--cancel-on TEXT`` cancels a goal as soon as a feedback message contains TEXT;
``--cancel-when-moving`` cancels it once /joint_states shows the arm moving, and then reports how
far the joints moved in the second after the goal ended (``moved_after_end``, rad);
``--say-when-moving`` prints ``arm moving`` at that moment instead (a test then acts on it).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from frida_interfaces.action import ManipulationAction
from frida_interfaces.msg import ManipulationTask

SERVER = "/manipulation/manipulation_action_server"
ORACLE = "/frida_bt/sim/oracle"
TIMEOUT = 10.0
ARM = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")
MOVING = 0.05
"""The arm counts as moving once a joint is this far from where it was when the goal was sent, rad."""


class Joints:
    def __init__(self, node) -> None:
        self.last: list[float] | None = None
        node.create_subscription(JointState, "/joint_states", self._on, 10)

    def _on(self, msg) -> None:
        self.last = [msg.position[msg.name.index(n)] for n in ARM]


def spread(samples: list[list[float]]) -> float:
    return max(max(s[i] for s in samples) - min(s[i] for s in samples) for i in range(len(ARM)))


def goal_of(command: str) -> ManipulationAction.Goal:
    kind, _, arg = command.partition(":")
    goal = ManipulationAction.Goal()
    if kind == "pick":
        goal.task_type = ManipulationTask.PICK
        goal.pick_params.object_name = arg
        goal.pick_params.in_configuration = False
    elif kind == "place":
        goal.task_type = ManipulationTask.PLACE
        goal.place_params.close_to = arg
    elif kind == "pick_closest":
        goal.task_type = ManipulationTask.PICK_CLOSEST
    else:
        raise SystemExit(f"unknown command {command}")
    return goal


def send(node, client, command: str, cancel_on: str | None, result_timeout: float, joints: Joints | None,
         when_moving: str = "cancel") -> dict:
    feedback: list[str] = []
    acted: list[bool] = []
    handle_box: list = []
    start = list(joints.last) if joints is not None and joints.last else None

    def moving() -> bool:
        return start is not None and joints.last is not None and \
            max(abs(a - b) for a, b in zip(joints.last, start)) > MOVING

    def on_feedback(msg) -> None:
        text = msg.feedback.execution_state
        feedback.append(text)
        if cancel_on and cancel_on in text and handle_box and not handle_box[1:]:
            handle_box.append(handle_box[0].cancel_goal_async())

    t0 = time.monotonic()
    future = client.send_goal_async(goal_of(command), feedback_callback=on_feedback)
    rclpy.spin_until_future_complete(node, future, timeout_sec=TIMEOUT)
    handle = future.result()
    if handle is None or not handle.accepted:
        return {"command": command, "accepted": False, "feedback": feedback}
    handle_box.append(handle)
    result_future = handle.get_result_async()
    deadline = time.monotonic() + result_timeout
    while not result_future.done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.02)
        if joints is not None and not acted and moving():
            acted.append(True)
            if when_moving == "cancel":
                handle_box.append(handle.cancel_goal_async())
            else:  # tell the test, which acts on it (kills serve sim mid-motion)
                print("arm moving", flush=True)
    wrapped = result_future.result() if result_future.done() else None
    if wrapped is None:
        return {"command": command, "accepted": True, "timed_out": True, "feedback": feedback,
                "wall_s": time.monotonic() - t0}
    ended = time.monotonic() - t0
    samples: list[list[float]] = []
    end = time.monotonic() + 1.0  # late feedback messages (the failure's) still arrive
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)
        if joints is not None and joints.last is not None:
            samples.append(list(joints.last))
    extra = {"moved_after_end": spread(samples), "cancel_sent": len(handle_box) > 1} if joints is not None else {}
    return {"command": command, "accepted": True, "status": int(wrapped.status), "ended_s": ended, **extra,
            "succeeded": wrapped.status == GoalStatus.STATUS_SUCCEEDED,
            "aborted": wrapped.status == GoalStatus.STATUS_ABORTED,
            "canceled": wrapped.status == GoalStatus.STATUS_CANCELED,
            "success": int(wrapped.result.success), "feedback": feedback, "wall_s": time.monotonic() - t0}


def ask_oracle(node, client) -> dict:
    if not client.wait_for_service(timeout_sec=TIMEOUT):
        return {}
    future = client.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(node, future, timeout_sec=TIMEOUT)
    answer = future.result()
    return json.loads(answer.message) if answer is not None and answer.success else {}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("commands", nargs="+")
    parser.add_argument("--cancel-on", default=None)
    parser.add_argument("--result-timeout", type=float, default=60.0)
    parser.add_argument("--cancel-when-moving", action="store_true")
    parser.add_argument("--say-when-moving", action="store_true", help="print 'arm moving' once it moves")
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("task_manager_stand_in")
    client = ActionClient(node, ManipulationAction, SERVER)
    joints = Joints(node) if args.cancel_when_moving or args.say_when_moving else None
    if not client.wait_for_server(timeout_sec=60.0):
        print(json.dumps({"error": f"no server {SERVER}"}), flush=True)
        return 1
    if joints is not None:
        deadline = time.monotonic() + 30.0
        while joints.last is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    oracle = node.create_client(Trigger, ORACLE)
    for command in args.commands:
        if command == "oracle":
            print(json.dumps({"command": "oracle", "oracle": ask_oracle(node, oracle)}), flush=True)
            continue
        when_moving = "say" if args.say_when_moving else "cancel"
        print(json.dumps(send(node, client, command, args.cancel_on, args.result_timeout, joints, when_moving)),
              flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
