"""``frida-bt serve manipulation``: a drop-in for FRIDA's manipulation_core, running frida_bt's trees.

It serves ``/manipulation/manipulation_action_server`` (ManipulationAction)
and ``/manipulation/go_to_hand_action_server`` (GoToHand) with FRIDA's wire
definitions unchanged, so FRIDA's task_manager calls it as it called
manipulation_core.  What differs is what the goal's end says:

* ``result.success`` is 1 exactly when the task succeeded, 0 otherwise;
* a failed task ends its goal **aborted** (manipulation_core always called
  ``succeed()``), a canceled one **canceled**, after the tree's safe stop
  (the runtime's cancel: running Jobs canceled, the arm stopped);
* feedback ``execution_state`` carries the path of the running node while the
  tree runs, and the failure's code, node and message as the last feedback
  (and in the log) when it fails.

Each goal becomes a tree run (:mod:`frida_bt.serve.tasks` says which) through
:func:`frida_bt.runtime.run` on one worker thread, so the backends are only
ever used from that thread; the pick result is kept between goals and given to
the next PLACE.  One goal runs at a time; a goal sent while another runs is
rejected.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from frida_bt import constants as C
from frida_bt.backends.bundle import Backends
from frida_bt.result import RunResult
from frida_bt.serve.owner import BackendThread
from frida_bt.serve.tasks import Goal, TaskPlanner, TreeCall, UnsupportedGoal
from frida_bt.types import Code, Failure, FailureKind

log = logging.getLogger("frida_bt.serve.manipulation")

NODE_NAME = "frida_bt_manipulation"
FEEDBACK_PERIOD = 0.1
"""Wall seconds between looks at the running node, for feedback."""
MAX_SIM_TIME = 600.0
"""A goal's tree fails with TIMEOUT past this much clock time, seconds."""


def running_path(root: Any) -> str:
    """Return the path of the deepest RUNNING node under ``root`` (``a/b/c``), '' when none runs."""
    from py_trees.common import Status

    names: list[str] = []
    node = root
    while node is not None and node.status is Status.RUNNING:
        names.append(node.name)
        node = next((c for c in getattr(node, "children", ()) if c.status is Status.RUNNING), None)
    return "/".join(names)


def failure_feedback(failure: Failure) -> str:
    """The last feedback of a failed goal: ``FAILURE CODE at NODE: message``."""
    return f"FAILURE {failure.code} at {failure.node or '?'}: {failure.message}"


@dataclass
class Run:
    """One goal's run on the worker thread, as the executor thread watches it."""

    call: TreeCall
    cancel: threading.Event = field(default_factory=threading.Event)
    done: threading.Event = field(default_factory=threading.Event)
    state: str = ""
    result: RunResult | None = None
    error: BaseException | None = None


class TreeWorker(BackendThread):
    """Runs tree calls one at a time on its own thread, over backends built once on that thread."""

    def __init__(self, build: Callable[[], Backends], seed: int) -> None:
        super().__init__("trees", build)
        self.seed = seed
        self._queue: queue.Queue[Run | None] = queue.Queue()

    def submit(self, call: TreeCall) -> Run:
        """Queue a run."""
        run = Run(call)
        self._queue.put(run)
        return run

    def stop(self) -> None:
        """Finish the queue and close the backends."""
        self._queue.put(None)
        self._thread.join(timeout=30.0)

    def _serve(self) -> None:
        try:
            while (run := self._queue.get()) is not None:
                self._run(run)
        finally:
            self._close()

    def _run(self, run: Run) -> None:
        from frida_bt.runtime import run as run_tree

        def on_tick(view: Any) -> None:
            if view.changed:
                run.state = running_path(view.root)

        try:
            run.result = run_tree(run.call.tree, run.call.params, backends=self.backends, seed=self.seed,
                                  cancel=run.cancel, inputs=run.call.inputs or None, max_sim_time=MAX_SIM_TIME,
                                  on_tick=on_tick)
        except BaseException as e:  # noqa: BLE001 - a bad goal fails that goal, not the server
            run.error = e
        finally:
            run.done.set()

    def _close(self) -> None:
        self.backends.close()


def goal_from_msg(msg: Any) -> Goal:
    """Read a ManipulationAction goal into a :class:`~frida_bt.serve.tasks.Goal`."""
    pick, place, pour = msg.pick_params, msg.place_params, msg.pour_params
    forced = place.forced_pose  # set when it has a position: a client may fill in a frame and leave it unused
    return Goal(task_type=int(msg.task_type), object_name=pick.object_name, in_configuration=bool(pick.in_configuration),
                scan_environment=bool(msg.scan_environment), close_to=place.close_to,
                special_request=place.special_request, is_shelf=bool(place.is_shelf), is_trash=bool(place.is_trash),
                forced_pose=any((forced.pose.position.x, forced.pose.position.y, forced.pose.position.z)),
                skip_initial_pose=bool(place.skip_initial_pose), pour_object=pour.object_name,
                bowl_name=pour.bowl_name, object_already_grasped=bool(pour.object_already_grasped))


class ManipulationServer:
    """ManipulationAction and GoToHand over frida_bt's trees."""

    def __init__(self, process: Any, worker: TreeWorker, trees_dir: Path | None = None) -> None:
        from rclpy.action import ActionServer, CancelResponse
        from rclpy.callback_groups import ReentrantCallbackGroup

        from frida_interfaces.action import GoToHand, ManipulationAction

        self.worker = worker
        self.planner = TaskPlanner(trees_dir)
        self.node = process.node(NODE_NAME)
        self._busy = threading.Lock()
        group = ReentrantCallbackGroup()
        self._servers = [
            ActionServer(self.node, ManipulationAction, C.MANIPULATION_ACTION_SERVER,
                         execute_callback=self._manipulation, goal_callback=self._accept,
                         cancel_callback=lambda _gh: CancelResponse.ACCEPT, callback_group=group),
            ActionServer(self.node, GoToHand, C.GO_TO_HAND_ACTION_SERVER,
                         execute_callback=self._go_to_hand, goal_callback=self._accept,
                         cancel_callback=lambda _gh: CancelResponse.ACCEPT, callback_group=group),
        ]
        self._types = {"manipulation": ManipulationAction, "go_to_hand": GoToHand}

    def _accept(self, _goal: Any) -> Any:
        from rclpy.action import GoalResponse

        if self._busy.locked():
            log.warning("goal rejected: another goal is running")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _manipulation(self, goal_handle: Any) -> Any:
        action = self._types["manipulation"]
        goal = goal_from_msg(goal_handle.request)
        try:
            call = self.planner.call_for(goal)
        except UnsupportedGoal as e:
            return self._refuse(goal_handle, action, e.failure)
        run = self._run(goal_handle, action, call)
        if run.result is not None:
            self.planner.finished(goal, run.result.ok, run.result.outputs)
        return self._result(action, run)

    def _go_to_hand(self, goal_handle: Any) -> Any:
        from frida_bt.backends.ros2 import convert

        action = self._types["go_to_hand"]
        try:
            point = convert.point_from_msg(goal_handle.request.point)
        except Exception as e:  # noqa: BLE001 - a point in a frame that needs TF
            failure = getattr(e, "failure", None) or Failure(FailureKind.PRECONDITION, Code.BACKEND_ERROR, str(e))
            return self._refuse(goal_handle, action, failure.at(failure.node or "go_to_hand_action_server"))
        offset = float(goal_handle.request.hand_offset) or C.HAND_OFFSET
        call = TreeCall(self.planner.trees / "go_to_hand.yaml", {"point": list(point.xyz), "offset": offset})
        return self._result(action, self._run(goal_handle, action, call))

    def _run(self, goal_handle: Any, action: Any, call: TreeCall) -> Run:
        """Run ``call`` on the worker; feed back the running node; end the goal as the run ended."""
        with self._busy:
            log.info("goal: %s", call.describe())
            run = self.worker.submit(call)
            feedback, sent = action.Feedback(), ""
            while not run.done.wait(FEEDBACK_PERIOD):
                if goal_handle.is_cancel_requested:
                    run.cancel.set()
                if run.state and run.state != sent:
                    sent = feedback.execution_state = run.state
                    goal_handle.publish_feedback(feedback)
            result = run.result
            if result is not None and result.ok:
                log.info("goal succeeded: %s (%.1f s sim, %.1f s wall)", call.describe(), result.sim_time_s,
                         result.wall_time_s)
                goal_handle.succeed()
                return run
            failure = result.failure if result is not None else _error_failure(run.error)
            feedback.execution_state = failure_feedback(failure)
            goal_handle.publish_feedback(feedback)
            log.error("goal failed: %s: %s", call.describe(), feedback.execution_state)
            if goal_handle.is_cancel_requested and failure.code == "CANCELED":
                goal_handle.canceled()
            else:
                goal_handle.abort()
            return run

    def _refuse(self, goal_handle: Any, action: Any, failure: Failure) -> Any:
        feedback = action.Feedback()
        feedback.execution_state = failure_feedback(failure)
        goal_handle.publish_feedback(feedback)
        log.error("goal refused: %s", feedback.execution_state)
        goal_handle.abort()
        result = action.Result()
        result.success = 0
        return result

    @staticmethod
    def _result(action: Any, run: Run) -> Any:
        result = action.Result()
        result.success = 1 if run.result is not None and run.result.ok else 0
        return result


def _error_failure(error: BaseException | None) -> Failure:
    return Failure(FailureKind.PRECONDITION, Code.BACKEND_ERROR,
                   f"{type(error).__name__}: {error}" if error is not None else "the run ended without a result",
                   "manipulation_action_server")


def serve(backend: str = "sim", seed: int = 0, scene: str | None = None, trees_dir: Path | None = None) -> int:
    """Run ``serve manipulation`` until SIGINT/SIGTERM; return the exit code."""
    from frida_bt.backends import make_backends
    from frida_bt.serve.ros import RosProcess

    process = RosProcess("serve_manipulation")
    worker = TreeWorker(lambda: make_backends(backend, seed=seed, scene=scene), seed)
    worker.start()
    ManipulationServer(process, worker, trees_dir)
    print(f"serve manipulation: ready (backend {backend})", flush=True)
    process.run(on_stop=worker.stop)
    return 0
