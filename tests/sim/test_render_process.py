"""Camera frames asked for in the compute worker come from the render process, and are the world's own."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from frida_bt.backends.jobs import ComputeJob, poll_settled
from frida_bt.backends.sim import world as world_module
from frida_bt.backends.sim.render_process import RENDERER
from frida_bt.backends.sim.world import SimConfig, SimWorld

pytestmark = pytest.mark.sim


def _in_worker(fn):
    job = ComputeJob("frame", fn)
    poll_settled(job)
    return job.result()


def _same_frame(a, b) -> None:
    assert np.array_equal(a.rgb, b.rgb)
    assert np.array_equal(a.depth, b.depth, equal_nan=True)
    assert np.array_equal(a.segmentation, b.segmentation)


def test_a_frame_rendered_for_the_worker_is_bit_identical_to_the_worlds_own(monkeypatch) -> None:
    in_process: list[str] = []
    local = world_module.render_image

    def recorded(*args, **kwargs):
        in_process.append(threading.current_thread().name)
        return local(*args, **kwargs)

    monkeypatch.setattr(world_module, "render_image", recorded)
    with SimWorld(SimConfig(scene="default", seed=4)) as w:
        w.arm.set_joint_velocities([0.6, -0.4, 0.2, 0.4, 0.6, -0.8])  # somewhere else than at load
        w.step(0.5)
        w.arm.stop()
        before = RENDERER.renders
        remote = _in_worker(w.camera.capture)
        assert RENDERER.renders == before + 1 and in_process == []  # the worker's frame came from the child
        own = w.camera.capture()
        assert in_process == ["MainThread"]
        _same_frame(remote, own)
        width, closing = w.gripper.width(), w.gripper.close()
        for _ in range(15):
            closing.poll()
            w.step(w.control_period)
        assert w.gripper.width() < width - 0.01  # the fingers' joints moved too
        _same_frame(_in_worker(w.camera.capture), w.camera.capture())


def test_the_replica_follows_a_world_reset_to_another_scene() -> None:
    with SimWorld(SimConfig(scene="default", seed=4)) as w:
        _same_frame(_in_worker(w.camera.capture), w.camera.capture())
        w.reset("clutter", 2)
        _same_frame(_in_worker(w.camera.capture), w.camera.capture())


@pytest.mark.parametrize("call, scene", [("rim_grasp", "pour"), ("flat_grasp", "cutlery"), ("update_octomap", "pour")])
def test_a_sampling_or_scanning_job_polled_by_a_tick_renders_every_frame_in_the_child(call: str, scene: str,
                                                                                       monkeypatch) -> None:
    from frida_bt.backends import make_backends
    from frida_bt.backends.base import JobStatus

    in_process: list[str] = []
    local = world_module.render_image
    monkeypatch.setattr(world_module, "render_image", lambda *a, **k: in_process.append("tick") or local(*a, **k))
    bundle = make_backends("sim", seed=0, scene=scene)
    world = bundle.world
    try:
        if call == "update_octomap":
            job, frames = bundle.motion.update_octomap(), 1
        else:
            label = "bowl" if call == "rim_grasp" else next(o.label for o in world.objects.values()
                                                            if o.spec.grasp == "flat")
            job, frames = getattr(bundle.perception, call)(label, 10), 10
        before, polls = RENDERER.renders, 0
        while job.poll() is JobStatus.RUNNING:  # as a host's tick: poll, step, poll again
            world.step(world.control_period)
            polls += 1
        assert job.poll() is JobStatus.SUCCEEDED, job.failure
        assert in_process == [] and RENDERER.renders - before >= frames
        assert polls >= 2 * frames - 1  # each frame took a poll to start and one to take its result
    finally:
        bundle.close()
