"""Which object the sim's oracle judges, and which the world counts as held: followed from the world side.

The task backends tell a :class:`~frida_bt.backends.base.TaskEvents` listener what
they are asked and what the planning scene does (perception: "the pick cloud of
``can``, near here"; motion: "``can`` is attached"); :class:`OracleTarget` is the
sim's listener.  It turns those events into the world's bookkeeping, so the
backends stay the plain perception and motion stacks a robot runs:

* the object a pick clusters (or flat-grasps) while nothing is held becomes the
  oracle's target (the nearest object with that label), so ``object=can`` in the
  default scene is judged on the can, whatever the scene's default target;
* an object attached in the planning scene is attached in the world too (its
  finger contacts are no arm collisions) and becomes the target; a detach releases it.
"""

from __future__ import annotations

import math

from frida_bt.backends.sim.world import SimWorld


class OracleTarget:
    """The sim's :class:`~frida_bt.backends.base.TaskEvents`: keeps ``world.target`` and ``world.attached``."""

    def __init__(self, world: SimWorld) -> None:
        self.world = world

    def picking(self, label: str, near: tuple[float, float, float] | None) -> None:
        """Make the object with ``label`` nearest ``near`` the target, unless something is held."""
        if self.world.attached:
            return
        named = [(name, o) for name, o in self.world.objects.items() if o.label == label]
        if not named:
            return
        if near is not None:
            named.sort(key=lambda item: math.dist(item[1].pose().position, near))
        self.world.target = named[0][0]

    def attached(self, object_id: str) -> None:
        """Attach a world object the planning scene attached; it is the target from now on."""
        if object_id in self.world.objects:
            self.world.attach(object_id)
            self.world.target = object_id

    def detached(self, object_id: str) -> None:
        """Release it in the world's bookkeeping."""
        self.world.detach(object_id)


__all__ = ["OracleTarget"]
