"""Camera images rendered in the compute child, for renders asked for in the compute worker.

pybullet's ``getCameraImage`` keeps the GIL for its whole call: about 50 ms
for a 640x480 TinyRenderer frame on this project's 2-core machines.  Run in
the compute worker (``detect``, ``pick_cloud``, ``place_cloud``), it stopped
the host's tick thread for that long: ``frida-bt bench embed`` measured host
ticks of 82-91 ms, blocked while the worker rendered.  The compute child
(``backends.child_process``) holds its own GIL, so the worker only waits on a
pipe, and the host ticks on.

The child keeps a replica of the world's scene: the world's layout builds the
same bodies with the same visual shapes and ids (``SimWorld._build``), and
before each render the parent sends every body's base pose and joint
positions, which is all that a render reads.  The replica's images are
bit-identical to the world's own (tests/sim/test_render_process.py),
so where a frame is rendered changes no result and no trace.

    image = RENDERER.render(scene, layout, states, width, height, view, projection)   # (rgba, zbuf, seg)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from frida_bt.backends.child_process import CHILD, ChildProcess

Image = tuple[np.ndarray, np.ndarray, np.ndarray]
"""rgba (H, W, 4) uint8, the z buffer (H, W) float32 and the segmentation (H, W) int32, as pybullet returns them."""
BodyState = tuple[int, Sequence[float], Sequence[float], list[float]]
"""A body id, its base position and orientation, and its joint positions."""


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
"""Which world the replica is of: the world's scene (a name, a path or a parsed spec) and seed."""


class RenderProcess:
    """Renders camera frames of a replica of the world in the compute child (``backends.child_process``).

    One per process (:data:`RENDERER`), used from the compute worker.  The child's
    replica follows the world it is asked to render: a world of another scene or
    seed rebuilds it.
    """

    def __init__(self, child: ChildProcess = CHILD) -> None:
        self._child = child

    @property
    def renders(self) -> int:
        """Frames rendered in the child so far."""
        return self._child.calls[RENDER_TARGET]

    def render(self, scene: SceneKey, layout: Any, states: list[BodyState], width: int, height: int,
               view: list[float], projection: Any) -> Image:
        """Render ``scene`` (built from its ``layout``) with its bodies at ``states``; the child is started
        and the replica built as needed."""
        image: Image = self._child.call(RENDER_TARGET, scene, layout, states, width, height, view, projection)
        return image

    def close(self) -> None:
        """End the child (idempotent); the next render starts another."""
        self._child.close()


_replica: dict[str, Any] = {}
"""In the child: the replica world and the scene it was built from."""


def render_replica(scene: SceneKey, layout: Any, states: list[BodyState], width: int, height: int,
                   view: list[float], projection: Any) -> Image:
    """In the child: (re)build the replica of ``scene`` if it is another, put its bodies at ``states``, render.

    The replica is built from the world's own layout and not settled: the scene is not checked or
    laid out again (a mesh object's file read and measured twice) and no physics runs, as every body
    is put where the world's is before each frame (the whole build, settling included, took 170-350 ms
    of a pick's first look before).
    """
    from frida_bt.backends.sim.world import SimConfig, SimWorld

    if "world" not in _replica:
        _replica["world"] = SimWorld(SimConfig(scene=layout, seed=layout.seed, settle=False))
    elif _replica["scene"] != scene:
        _replica["world"].reset(layout, layout.seed)
    _replica["scene"] = scene
    world = _replica["world"]
    set_body_states(world.p, world.client, states)
    return render_image(world.p, world.client, width, height, view, projection)


RENDER_TARGET = f"{__name__}:render_replica"
"""The compute child's name for :func:`render_replica`."""
RENDERER = RenderProcess()
"""The process's renderer in the child (the sim camera's renders in the compute worker)."""
