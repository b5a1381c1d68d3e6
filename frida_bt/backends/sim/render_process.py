"""Camera images rendered in a child process, for renders asked for in the compute worker.

pybullet's ``getCameraImage`` keeps the GIL for its whole call: about 50 ms
for a 640x480 TinyRenderer frame on this project's 2-core machines.  Run in
the compute worker (``detect``, ``pick_cloud``, ``place_cloud``), it stopped
the host's tick thread for that long: ``frida-bt bench embed`` measured host
ticks of 82-91 ms, blocked while the worker rendered.  A child process holds
its own GIL, so the worker only waits on a pipe, and the host ticks on.

The child keeps a replica of the world's scene: the same scene and seed build
the same bodies with the same visual shapes and ids (``SimWorld._build``), and
before each render the parent sends every body's base pose and joint
positions, which is all that a render reads.  The replica's images are
bit-identical to the world's own (tests/sim/test_render_process.py),
so where a frame is rendered changes no result and no trace.

    image = RENDERER.render(world, width, height, view, projection)   # (rgba, zbuf, seg)
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
from collections.abc import Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np

Image = tuple[np.ndarray, np.ndarray, np.ndarray]
"""rgba (H, W, 4) uint8, the z buffer (H, W) float32 and the segmentation (H, W) int32, as pybullet returns them."""
BodyState = tuple[int, Sequence[float], Sequence[float], list[float]]
"""A body id, its base position and orientation, and its joint positions."""
START_TIMEOUT_S = 120.0
"""How long the child may take to start and build a scene (imports and URDF loading on a busy machine)."""


def body_states(p: Any, client: int) -> list[BodyState]:
    """Every body's base pose and joint positions: what a render of the world reads."""
    out: list[BodyState] = []
    for i in range(p.getNumBodies(physicsClientId=client)):
        body = p.getBodyUniqueId(i, physicsClientId=client)
        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=client)
        n = p.getNumJoints(body, physicsClientId=client)
        joints = [s[0] for s in p.getJointStates(body, range(n), physicsClientId=client)] if n else []
        out.append((body, position, orientation, joints))
    return out


def set_body_states(p: Any, client: int, states: list[BodyState]) -> None:
    """Put every body where ``states`` says (the replica's side of :func:`body_states`)."""
    if len(states) != p.getNumBodies(physicsClientId=client):
        raise RuntimeError(f"the render replica has {p.getNumBodies(physicsClientId=client)} bodies, "
                           f"the world {len(states)}: it was built from another scene")
    for body, position, orientation, joints in states:
        p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)
        for j, q in enumerate(joints):
            p.resetJointState(body, j, q, physicsClientId=client)


def render_image(p: Any, client: int, width: int, height: int, view: list[float], projection: Any) -> Image:
    """One TinyRenderer frame without shadows (the sim camera's settings)."""
    _, _, rgba, zbuf, seg = p.getCameraImage(width, height, viewMatrix=view, projectionMatrix=projection,
                                             renderer=p.ER_TINY_RENDERER, shadow=0, physicsClientId=client)
    return (np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4), np.asarray(zbuf, dtype=np.float32)
            .reshape(height, width), np.asarray(seg, dtype=np.int32).reshape(height, width))


SceneKey = tuple[Any, int]
"""What the replica is built from: the world's scene (a name, a path or a parsed spec) and seed."""


class RenderProcess:
    """A child process that renders camera frames of a replica of the world; started on first use.

    One per process (:data:`RENDERER`), used from one thread at a time (the compute
    worker; a lock guards it otherwise).  It follows the world it is asked to render:
    a world of another scene or seed rebuilds the replica.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._conn: Any = None
        self._process: Any = None
        self._scene: SceneKey | None = None
        self.renders = 0
        """Frames rendered in the child so far."""

    def render(self, scene: SceneKey, states: list[BodyState], width: int, height: int, view: list[float],
               projection: Any) -> Image:
        """Render ``scene`` with its bodies at ``states``; the child is started and the replica built as needed."""
        with self._lock:
            conn = self._started()
            if self._scene is None or self._scene != scene:
                self._call(conn, ("scene", scene))
                self._scene = scene
            image: Image = self._call(conn, ("render", states, width, height, view, projection))
            self.renders += 1
            return image

    def close(self) -> None:
        """End the child (idempotent); the next render starts another."""
        with self._lock:
            if self._process is None:
                return
            try:
                self._conn.send(("close",))
            except OSError:
                pass  # already gone
            try:
                self._process.wait(10.0)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
            self._conn.close()
            self._conn = self._process = self._scene = None

    def _started(self) -> Connection:
        if self._process is not None and self._process.poll() is None:
            return self._conn
        # A fresh interpreter, not multiprocessing's fork (the parent has threads and a pybullet
        # client) nor its spawn (which re-runs the host's main script unless it is guarded).
        ours, theirs = socket.socketpair()
        root = str(Path(__file__).resolve().parents[3])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))}
        self._process = subprocess.Popen(
            [sys.executable, "-m", __name__, str(theirs.fileno())], pass_fds=[theirs.fileno()],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, env=env)
        theirs.close()
        self._conn, self._scene = Connection(ours.detach()), None
        return self._conn

    def _call(self, conn: Connection, message: tuple[Any, ...]) -> Any:
        conn.send(message)
        if not conn.poll(START_TIMEOUT_S):
            raise RuntimeError(f"the render process did not answer {message[0]!r} in {START_TIMEOUT_S:g} s")
        try:
            ok, value = conn.recv()
        except EOFError:
            raise RuntimeError(f"the render process ended on {message[0]!r} (its error is on stderr)") from None
        if not ok:
            raise RuntimeError(f"the render process failed on {message[0]!r}: {value}")
        return value


def _serve(conn: Connection) -> None:
    """The child: build replicas and render them until told to close (or the parent goes away)."""
    from frida_bt.backends.sim.world import SimConfig, SimWorld

    world: SimWorld | None = None
    try:
        while True:
            try:
                message = conn.recv()
            except EOFError:
                return
            if message[0] == "close":
                return
            try:
                if message[0] == "scene":
                    scene, seed = message[1]
                    if world is None:
                        world = SimWorld(SimConfig(scene=scene, seed=seed))
                    else:
                        world.reset(scene, seed)
                    conn.send((True, None))
                else:
                    _, states, width, height, view, projection = message
                    assert world is not None, "a scene comes before the first render"
                    set_body_states(world.p, world.client, states)
                    conn.send((True, render_image(world.p, world.client, width, height, view, projection)))
            except Exception as e:  # noqa: BLE001 - reported to the parent, which raises it there
                conn.send((False, f"{type(e).__name__}: {e}"))
    finally:
        if world is not None:
            world.close()


RENDERER = RenderProcess()
"""The process's render child (the sim camera's renders in the compute worker)."""



if __name__ == "__main__":
    _serve(Connection(int(sys.argv[1])))
