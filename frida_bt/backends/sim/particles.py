"""Pour particles: small rigid spheres that start inside a container and are counted where they end.

A particle is "in" a container when it lies inside the container's inner
cylinder (in the container's own frame, so a tilted cup still counts what it
holds); everything else is spilled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .geometry import pose_transform
from .objects import BASE, SimObject


@dataclass(frozen=True)
class ParticleSpec:
    """How many spheres, their radius (m) and mass (kg), and which object holds them at the start."""

    count: int = 20
    container: str = "cup"
    radius: float = 0.006
    mass: float = 0.002


class Particles:
    """The spheres of one scene and the counting of where they are."""

    def __init__(self, p: Any, client: int, spec: ParticleSpec, container: SimObject) -> None:
        self._p = p
        self._client = client
        self.spec = spec
        self.bodies = self._spawn(container)

    def _spawn(self, container: SimObject) -> list[int]:
        p, c, r = self._p, self._client, self.spec.radius
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=c)
        visual = p.createVisualShape(p.GEOM_SPHERE, radius=r, rgbaColor=[0.95, 0.55, 0.1, 1.0], physicsClientId=c)
        frame = pose_transform(*_base(p, c, container.body_id))
        inner = container.spec.inner_radius - r - 0.002
        per_layer = max(1, int((inner / (2.2 * r)) ** 2 * math.pi * 0.6))
        bottom = -container.spec.height / 2 + BASE + r + 0.001
        bodies = []
        for i in range(self.spec.count):
            layer, k = divmod(i, per_layer)
            ring = math.sqrt((k + 0.5) / per_layer) * inner
            angle = k * 2.39996  # golden angle: an even spread in the disc
            local = np.array([ring * math.cos(angle), ring * math.sin(angle), bottom + layer * 2.1 * r, 1.0])
            position = (frame @ local)[:3]
            body = p.createMultiBody(self.spec.mass, shape, visual, basePosition=position.tolist(),
                                     physicsClientId=c)
            p.changeDynamics(body, -1, lateralFriction=0.4, rollingFriction=0.001, restitution=0.0,
                             activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=c)
            bodies.append(body)
        return bodies

    def positions(self) -> np.ndarray:
        """Return the particle centres, (N, 3) metres in link_base."""
        return np.array([self._p.getBasePositionAndOrientation(b, physicsClientId=self._client)[0]
                         for b in self.bodies], dtype=np.float64).reshape(-1, 3)

    def count_inside(self, container: SimObject) -> int:
        """Return how many particles lie inside ``container``'s inner cylinder."""
        frame = pose_transform(*_base(self._p, self._client, container.body_id))
        pts = self.positions()
        local = (pts - frame[:3, 3]) @ frame[:3, :3]
        h = container.spec.height / 2
        radial = np.hypot(local[:, 0], local[:, 1])
        inside = (radial < container.spec.inner_radius) & (local[:, 2] > -h) & (local[:, 2] < h + self.spec.radius)
        return int(inside.sum())


def _base(p: Any, client: int, body: int) -> tuple[Any, Any]:
    return p.getBasePositionAndOrientation(body, physicsClientId=client)
