"""A stand-in for FRIDA's task_manager: sends ManipulationAction goals as manipulation_tasks.py does.

Only rclpy and frida_interfaces, so it talks to ``frida-bt serve manipulation`` exactly as FRIDA's
own client would: ``send_goal_async``, ``spin_until_future_complete`` with a timeout, then
``get_result_async`` and ``if result.success:``.  One JSON line per goal on stdout:

    python serve_task_manager.py pick:bottle place [--cancel-on TEXT] [--result-timeout S]

``--cancel-on TEXT`` cancels a goal as soon as a feedback message contains TEXT.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient

from frida_interfaces.action import ManipulationAction
from frida_interfaces.msg import ManipulationTask

SERVER = "/manipulation/manipulation_action_server"
TIMEOUT = 10.0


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


def send(node, client, command: str, cancel_on: str | None, result_timeout: float) -> dict:
    feedback: list[str] = []
    handle_box: list = []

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
    rclpy.spin_until_future_complete(node, result_future, timeout_sec=result_timeout)
    wrapped = result_future.result()
    if wrapped is None:
        return {"command": command, "accepted": True, "timed_out": True, "feedback": feedback,
                "wall_s": time.monotonic() - t0}
    end = time.monotonic() + 0.5  # late feedback messages (the failure's) still arrive
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    return {"command": command, "accepted": True, "status": int(wrapped.status),
            "succeeded": wrapped.status == GoalStatus.STATUS_SUCCEEDED,
            "aborted": wrapped.status == GoalStatus.STATUS_ABORTED,
            "canceled": wrapped.status == GoalStatus.STATUS_CANCELED,
            "success": int(wrapped.result.success), "feedback": feedback, "wall_s": time.monotonic() - t0}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("commands", nargs="+")
    parser.add_argument("--cancel-on", default=None)
    parser.add_argument("--result-timeout", type=float, default=60.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("task_manager_stand_in")
    client = ActionClient(node, ManipulationAction, SERVER)
    if not client.wait_for_server(timeout_sec=60.0):
        print(json.dumps({"error": f"no server {SERVER}"}), flush=True)
        return 1
    for command in args.commands:
        print(json.dumps(send(node, client, command, args.cancel_on, args.result_timeout)), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
