"""The typed Backends bundle, BackendOptions and RunOptions: what a run is built from."""

from __future__ import annotations

from typing import Any

import py_trees
import pytest

from frida_bt.backends import complete, make_backends
from frida_bt.backends.bundle import BackendMissing, BackendOptions, Backends
from frida_bt.behaviours.base import BEHAVIOURS
from frida_bt.clock import SimClock
from frida_bt.errors import UsageError
from frida_bt.run_options import RunOptions
from frida_bt.runtime import run

PICK = "trees/pick.yaml"


class ListRecorder:
    """A recorder that keeps what it is told."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []
        self.closed = False

    def set_time(self, sim_time_s: float) -> None:
        pass

    def log_status(self, node_path: str, status: str) -> None:
        self.lines.append((node_path, status))

    def log_text(self, entity: str, text: str, level: str = "INFO") -> None:
        self.lines.append((entity, text))

    def close(self) -> None:
        self.closed = True


def test_a_fake_bundle_sets_every_leaf_up_with_the_same_backends() -> None:
    bundle = make_backends("fake", seed=0)
    assert isinstance(bundle, Backends) and bundle.world is None and bundle.rng is not None
    move = BEHAVIOURS.get("move_joints")("move", None)
    py_trees.trees.BehaviourTree(move).setup(**bundle)  # the mapping view is the setup kwargs
    assert move.backends.motion is bundle.motion and move.backends.script is bundle.script
    assert move.clock is bundle.clock
    assert set(bundle) == {"perception", "grasping", "placing", "motion", "gripper", "clock", "rng", "recorder", "script"}


def test_a_leaf_without_a_backend_it_needs_fails_in_setup_naming_it() -> None:
    move = BEHAVIOURS.get("move_joints")("move", None)
    with pytest.raises(BackendMissing, match="behaviour 'move' needs backend\\(s\\) motion"):
        move.setup(gripper=object(), clock=SimClock())


def test_an_absent_backend_says_which_one_when_used() -> None:
    bundle = Backends.of({"gripper": object()})
    assert not bundle.has("motion") and "motion" not in bundle
    with pytest.raises(BackendMissing, match="no 'motion' backend in this bundle \\(wanted its stop\\)"):
        bundle.motion.stop()
    assert not hasattr(bundle.motion, "__deepcopy__")  # copy and hasattr() probes are no use of it


def test_setup_kwargs_a_bundle_has_no_field_for_are_kept_as_extra() -> None:
    node = object()
    bundle = Backends.of({"motion": object(), "ros2_node": node, "clock": None})
    assert bundle.extra == {"ros2_node": node} and bundle["ros2_node"] is node and bundle.clock is None
    assert complete(bundle, seed=0).clock is not None  # a bundle without a clock runs on a fresh SimClock


def test_backend_options_take_the_bundle_s_own_options_as_extra() -> None:
    opts = BackendOptions.of(seed=4, wait=2.5)
    assert (opts.seed, opts.extra) == (4, {"wait": 2.5})
    assert BackendOptions.of(opts, scene="clutter", deadlines=None).extra == {"wait": 2.5, "deadlines": None}
    with pytest.raises(UsageError, match="backend 'fake' takes no options, got: wait"):
        make_backends("fake", opts)


def test_the_recorder_is_given_when_the_bundle_is_built() -> None:
    recorder = ListRecorder()
    assert make_backends("fake", seed=0, recorder=recorder).recorder is recorder


def test_run_takes_run_options_or_the_same_fields_by_name() -> None:
    by_object = run(PICK, {"object": "bottle"}, RunOptions(backends="fake", seed=3, max_sim_time=200.0))
    by_name = run(PICK, {"object": "bottle"}, backends="fake", seed=3, max_sim_time=200.0)
    assert by_object.status == by_name.status == "SUCCESS"
    assert (by_object.ticks, by_object.sim_time_s) == (by_name.ticks, by_name.sim_time_s)
    assert by_object.outputs["pick_result"] == by_name.outputs["pick_result"]


def test_a_recorder_the_run_is_given_reaches_the_bundle_and_logs_the_run(make_tree: Any,
                                                                          backends: dict[str, Any]) -> None:
    recorder = ListRecorder()
    run(make_tree({"ticks": 1}), None, RunOptions(backends=backends, record=recorder))
    assert ("run", "SUCCESS") in recorder.lines and recorder.closed


def test_an_unknown_run_option_is_a_usage_error_that_lists_the_known_ones() -> None:
    with pytest.raises(UsageError, match="run\\(\\): unknown option\\(s\\) sede; known: after_cancel, backend_options"):
        run(PICK, {"object": "bottle"}, backends="fake", sede=3)
    with pytest.raises(UsageError, match="after_cancel must be 'hold' or 'safe_pose', got 'later'"):
        RunOptions(after_cancel="later")
