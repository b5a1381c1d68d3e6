"""Collision checking: coal convex hulls, exact, a batch of states per C++ call.

The checker answers "is configuration q free?" for the planner, IK, the
cartesian mover and path validation.  The model is the robot's convex hulls
(``RobotModel.geometry``) plus the scene: primitives, attached objects, the
occupancy map as a coal OcTree.  Pairs checked:

* self: robot x robot, except geometries on the same or adjacent joints (the
  gripper's parts all sit on joint 6 once the fingers are locked);
* environment: every moving robot geometry x every scene object (the fixed
  base is skipped: it stands on the table);
* attached objects x the environment and x the robot, except what is on the
  wrist (the fingers hold it).

``checker.allowing(ids)`` (MotionOptions.allowed_contacts) is the checker that
switches off every pair involving the named objects: the target during
approach and grasp, or the held object while it is lifted off the table.  Each
query takes the checker of its own allowed set, so no query changes what
another sees; the checkers of one scene share a cache, one per allowed set,
each rebuilt only when the scene changes.

A batch of states goes to pinocchio's broad-phase pool in one call
(``computeCollisionsInParallel`` on one thread): per state it places the
geometries, prunes the pairs with coal's AABB tree (conservative) and decides
the rest on the hulls, so the answer is coal's.  About 7 us a state and 9 us a
call, where the numpy sphere broad phase this replaces cost about 100 us a
call before any state and could not stop an edge at its first contact (89% of
the plan bench's time was there).  Edges go in bisection order and stop at
their first contact.  A search may look at every 4th state of an edge only
(``stride``) and have its result checked at every state afterwards: the states
of the coarse look are the first of the bisection order, so the full check
adds only the others.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from functools import lru_cache

import coal
import numpy as np
import pinocchio as pin

from frida_bt.backends.motion.robot_model import JointLimits, RobotModel
from frida_bt.backends.motion.scene import PlanningScene
from frida_bt.backends.motion.tilt import TiltLimit
from frida_bt.types import CollisionObject

NEVER_COLLIDING = frozenset({
    ("link1_0", "link3_0"), ("link3_0", "link5_0"), ("link3_0", "link6_0"),
    ("link4_0", "left_finger_0"), ("link4_0", "left_inner_knuckle_0"),
    ("link4_0", "right_finger_0"), ("link4_0", "right_inner_knuckle_0"),
})
"""Robot pairs that never touched in 20,000 uniform configurations within the planning limits
(MoveIt's "never in collision" SRDF entries); tests/motion re-derive this on a smaller sample."""


MAX_ALLOWED_SETS = 16
"""Checkers (each with its own coal model) kept per scene, one per allowed set."""

Allowed = str | frozenset[str]
"""What a checker ignores: every contact of a scene object (its id), or one pair's contact (two ids)."""


STATES_PER_CALL = 256
"""States per call of pinocchio's pool.  It keeps the GIL for a whole call, about 10 us a state: a batch
of 5,000 states in the compute worker kept every other thread (a host's tick) out for 52 ms, measured;
in calls of 256 the longest such wait was 9 ms.  An edge (tens of states) is still one call."""


class CollisionChecker:
    """Exact (coal) validity of arm configurations against a :class:`PlanningScene`.

    Args:
        robot: the arm model.
        scene: the planning scene (read, never modified).
        broad_phase: prune pairs with coal's AABB tree (False: every pair on the hulls, the
            reference the tests compare with).
        allowed: scene object ids whose contacts do not count, and pairs of ids (a frozenset of
            two) whose contact with each other alone does not count (use :meth:`allowing`).
    """

    def __init__(self, robot: RobotModel, scene: PlanningScene, *, broad_phase: bool = True,
                 allowed: Sequence[Allowed] = (), _family: dict[frozenset[Allowed], CollisionChecker] | None = None
                 ) -> None:
        self.robot = robot
        self.scene = scene
        self.broad_phase = broad_phase
        self.checks = 0
        """States decided so far (by the limits, the tilt or coal)."""
        self._built: tuple[int, frozenset[Allowed]] | None = None
        self._free_edges: dict[tuple[object, ...], int] = {}
        self._allowed: frozenset[Allowed] = frozenset(allowed)
        self._family = _family if _family is not None else {}
        self._family.setdefault(self._allowed, self)
        self.limits = robot.limits
        self.tilt: TiltLimit | None = None
        """An orientation limit valid states must also meet (carrying a held object), or None."""

    # ------------------------------------------------------------------ configuration

    @property
    def allowed(self) -> frozenset[Allowed]:
        """The scene object ids (and id pairs) whose contacts this checker ignores."""
        return self._allowed

    def allowing(self, allowed: Sequence[Allowed]) -> CollisionChecker:
        """Return the checker of this scene that ignores contacts with ``allowed`` (one per set, cached).

        A plan or a reach check takes the checker of its own allowed set for its whole query,
        instead of reconfiguring a shared one: the old ``configure(allowed)`` before each query
        made every query's answer depend on which query had configured the checker last.
        """
        key = frozenset(allowed)
        found = self._family.get(key)
        if found is None:
            if len(self._family) >= MAX_ALLOWED_SETS:  # a long session with many targets: start over
                self._family.clear()
                self._family[self._allowed] = self
            found = CollisionChecker(self.robot, self.scene, broad_phase=self.broad_phase, allowed=key,
                                     _family=self._family)
        return found

    @property
    def limits(self) -> JointLimits:
        """The joint limits a valid state must be within (the planning limits unless widened)."""
        return self._limits

    @limits.setter
    def limits(self, limits: JointLimits) -> None:
        self._limits = limits
        # With the 1e-9 rad slack of JointLimits.contains, as floats: six comparisons in Python
        # cost a fraction of numpy's calls on a 6-vector.
        self._lower_array, self._upper_array = limits.lower - 1e-9, limits.upper + 1e-9
        self._lower, self._upper = self._lower_array.tolist(), self._upper_array.tolist()

    @contextmanager
    def within(self, limits: JointLimits) -> Iterator[None]:
        """Judge states against ``limits`` inside the block (e.g. a start beyond +-pi).

        Remembered free edges stay sound: limits are a box, so an edge is within them exactly
        when its two ends are, and a remembered edge's ends are checked against the current limits.
        """
        saved, self.limits = self.limits, limits
        try:
            yield
        finally:
            self.limits = saved

    @contextmanager
    def keeping(self, tilt: TiltLimit | None) -> Iterator[None]:
        """Judge states against ``tilt`` too inside the block (None: no orientation limit)."""
        saved, self.tilt = self.tilt, tilt
        try:
            yield
        finally:
            self.tilt = saved

    def _within_limits(self, q: np.ndarray) -> bool:
        return all(lo <= x <= hi for lo, x, hi in zip(self._lower, np.asarray(q, dtype=float).tolist(), self._upper))

    def _ensure(self) -> None:
        if self._built != (self.scene.version, self._allowed):
            self._build()
            self._built = (self.scene.version, self._allowed)

    # ------------------------------------------------------------------ queries

    def valid(self, q: Sequence[float]) -> bool:
        """Return True when ``q`` (rad) is within limits and collision-free.

        One state, as OMPL's sampler asks: the limits as floats and one C++ call, without the
        batch screen of :meth:`first_invalid` (its numpy calls cost more than coal's check).
        """
        self._ensure()
        q = np.asarray(q, dtype=float)
        self.checks += 1
        if not self._within_limits(q) or (self.tilt is not None and not self.tilt.ok_batch(q[None])[0]):
            return False
        return not self._collide(q[None], stop_at_first=True)[0]

    def first_invalid(self, qs: np.ndarray) -> int | None:
        """Return the index of the first invalid configuration of ``qs`` (N, 6), or None."""
        qs, out = self._screen(qs)
        end = int(np.argmax(out)) if out.any() else len(qs)
        hit = self._first_collision(qs[:end])
        if hit is not None:
            return hit
        if end == len(qs):
            return None
        self.checks += 1  # the first state out of the limits or the tilt
        return end

    def valid_batch(self, qs: np.ndarray) -> np.ndarray:
        """Return a (N,) boolean array: True where the configuration is valid."""
        qs, out = self._screen(qs)
        self.checks += len(qs)
        ok = ~out
        if ok.any():
            ok[ok] = ~self._collide(qs[ok], stop_at_first=False)
        return ok

    def _screen(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(qs (N, 6), out of limits or tilt (N,))``."""
        self._ensure()
        qs = np.atleast_2d(qs)
        out = np.any((qs < self._lower_array) | (qs > self._upper_array), axis=1)
        if self.tilt is not None:
            out |= ~self.tilt.ok_batch(qs)
        return qs, out

    def _first_collision(self, qs: np.ndarray) -> int | None:
        """Index of the first colliding state of ``qs`` in order, or None (coal stops there)."""
        if not len(qs):
            return None
        hits = self._collide(qs, stop_at_first=True)
        if not hits.any():  # the array's own any(): np.any's dispatch costs more than a state
            self.checks += len(qs)
            return None
        first = int(hits.argmax())
        self.checks += first + 1
        return first

    def motion_valid(self, qa: np.ndarray, qb: np.ndarray, resolution: float, stride: int = 1) -> bool:
        """Return True when the straight joint-space segment qa -> qb is free at ``resolution`` rad (L2).

        Every state of the segment but ``qa`` is checked (OMPL's convention: the start is valid),
        as :func:`interpolate` places them, in one batch in bisection order (the last state, the
        middle, the quarters, ...) that stops at the first contact: a blocked edge is found in
        a few states.

        ``stride`` (a power of two) checks only every ``stride``-th of those states and the last:
        a coarse look for a search whose result is checked again at stride 1.  They are the first
        states of the bisection order, so a later check at a finer stride checks only the rest
        (a power of two, so that a finer stride's states include a coarser one's).

        Segments found free are remembered with their stride (both ways, until the scene or the
        allowed set changes), so re-validating a path made of checked segments -- OMPL's
        ``check()`` after smoothing -- checks only the states no earlier check covered.
        """
        if stride < 1 or stride & (stride - 1):
            raise ValueError(f"stride must be a power of two, got {stride}")
        self._ensure()
        qa, qb = np.asarray(qa, dtype=float), np.asarray(qb, dtype=float)
        tilt = None if self.tilt is None else self.tilt.key()
        key = (qa.tobytes(), qb.tobytes(), resolution, tilt)
        done = self._free_edges.get(key)  # the stride it was found free at: every state of a finer one
        if done is not None and done <= stride:
            return self._within_limits(qa) and self._within_limits(qb)
        delta = qb - qa
        n = max(1, math.ceil(math.sqrt(delta.dot(delta)) / resolution))  # as interpolate() counts
        # A box holds the segment's states when it holds the first and the last one.
        if not (self._within_limits(qa + (1 / n) * delta) and self._within_limits(qb)):
            self.checks += 1
            return False
        first = 0 if done is None else _strided_count(n, done)
        states = qa + _bisection_steps(n)[first:_strided_count(n, stride), None] * delta
        if self.tilt is not None and not self.tilt.ok_batch(states).all():
            self.checks += 1
            return False
        if self._first_collision(states) is not None:
            return False
        if len(self._free_edges) > 200_000:
            self._free_edges.clear()
        self._free_edges[key] = stride
        self._free_edges[(key[1], key[0], resolution, tilt)] = stride
        return True

    def path_valid(self, path: np.ndarray, resolution: float) -> bool:
        """Return True when every segment of ``path`` (M, 6) is free, its first state included."""
        return self.first_invalid(densify(path, resolution)) is None

    def collisions(self, q: Sequence[float]) -> list[tuple[str, str]]:
        """Return the colliding (geometry, geometry) name pairs at ``q``: for error messages."""
        self._ensure()
        pin.computeCollisions(self.robot.model, self.robot.data, self._gmodel, self._gdata,
                              np.asarray(q, dtype=float), False)  # all pairs: name every contact
        names = self._gmodel.geometryObjects
        out = []
        for k, res in enumerate(self._gdata.collisionResults):
            if self._gdata.activeCollisionPairs[k] and res.isCollision():
                pair = self._gmodel.collisionPairs[k]
                out.append((names[pair.first].name, names[pair.second].name))
        return out

    def rising_contacts(self, q: Sequence[float]) -> tuple[frozenset[str], ...]:
        """Return the (held object, scene object) pairs in contact at ``q`` that lifting the held object
        straight up cannot deepen: both upright prisms (boxes turned about z, upright cylinders: what
        pick perception fits, from the table up), the scene object's top no higher than the held one's.

        Rising by t, the held prism's height span [b + t, h + t] meets the other's [b', h'] (h' <= h)
        over h' - max(b', b + t): never more than at the start, over the same xy overlap.  At the start
        the real bodies are apart (the arm holds the object there); it is the padded, table-filled
        primitives that overlap, as a blob's far side, split off as a neighbour, overlaps the blob.
        """
        joints = self.robot.fk_batch(np.asarray(q, dtype=float)[None])[0]
        out = []
        for a, b in self.collisions(q):
            held_id, other_id = (a, b) if a in self.scene.attached else (b, a)
            held, other = self.scene.attached.get(held_id), self.scene.objects.get(other_id)
            if held is None or other is None:
                continue
            held_pose = joints[held.joint - 1] @ held.obj.pose.matrix()
            top, other_top = _upright_top(held.obj, held_pose), _upright_top(other, other.pose.matrix())
            if top is not None and other_top is not None and other_top <= top:
                out.append(frozenset((held_id, other_id)))
        return tuple(out)

    def pair_names(self) -> list[tuple[str, str]]:
        """Return the checked (geometry, geometry) name pairs for the current scene and allowed set."""
        self._ensure()
        names = self._gmodel.geometryObjects
        return [(names[p.first].name, names[p.second].name) for p in self._gmodel.collisionPairs]

    # ------------------------------------------------------------------ exact model

    def _collide(self, qs: np.ndarray, stop_at_first: bool) -> np.ndarray:
        """Return (N,) True where coal finds a contact, :data:`STATES_PER_CALL` states per C++ call.

        ``stop_at_first``: the batch ends at its first contact (later entries stay False).
        """
        if not self.broad_phase:
            return np.array([self._exact_all(q) for q in qs], dtype=bool)
        if len(qs) <= STATES_PER_CALL:  # an edge: one call, its answer as it comes
            answer: np.ndarray = pin.computeCollisionsInParallel(1, self._pool, np.asfortranarray(qs.T), True,
                                                                 stop_at_first)
            return answer
        hits = np.zeros(len(qs), dtype=bool)
        for start in range(0, len(qs), STATES_PER_CALL):
            part = qs[start:start + STATES_PER_CALL]
            found = pin.computeCollisionsInParallel(1, self._pool, np.asfortranarray(part.T), True, stop_at_first)
            hits[start:start + len(part)] = found
            if stop_at_first and found.any():
                break
        return hits

    def _exact_all(self, q: np.ndarray) -> bool:
        """Every pair on the hulls, no broad phase (the reference the pool is tested against)."""
        return bool(pin.computeCollisions(self.robot.model, self.robot.data, self._gmodel, self._gdata, q, True))

    def _build(self) -> None:
        """Rebuild the coal geometry model, its pairs and the broad-phase pool."""
        self._free_edges = {}
        gm = pin.GeometryModel()
        for go in self.robot.geometry.geometryObjects:
            gm.addGeometryObject(pin.GeometryObject(go.name, go.parentJoint, go.parentFrame, go.placement, go.geometry))
        pad = self.scene.padding
        env: list[tuple[str, int]] = []  # (object id, geometry index)
        for obj in self.scene.objects.values():
            env.append((obj.id, gm.addGeometryObject(_geometry(obj, 0, pad))))
        octree = self.scene.octomap.coal_geometry()
        if octree is not None:
            env.append(("octomap", gm.addGeometryObject(pin.GeometryObject("octomap", 0, 0, pin.SE3.Identity(), octree))))
        held: list[tuple[str, int]] = []
        for name, att in self.scene.attached.items():
            held.append((name, gm.addGeometryObject(_geometry(att.obj, att.joint, pad))))
        joint = [g.parentJoint for g in gm.geometryObjects]
        owner_name = {i: name for name, i in env + held}
        env_set = {i for _, i in env}
        self._names = [g.name for g in gm.geometryObjects]
        pairs = []
        for a in range(gm.ngeoms):
            for b in range(a + 1, gm.ngeoms):
                if self._pair_wanted(a, b, env_set, joint, owner_name):
                    pairs.append((a, b))
        for a, b in pairs:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        self._gmodel, self._gdata = gm, pin.GeometryData(gm)
        self._pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(self.robot.model, gm, 1)
        for gd in [self._gdata, *self._pool.getGeometryDatas()]:
            _cold_start(gd)

    def _pair_wanted(self, a: int, b: int, env: set[int], joint: list[int], owner: dict[int, str]) -> bool:
        if owner.get(a) in self._allowed or owner.get(b) in self._allowed:
            return False
        if frozenset((owner.get(a), owner.get(b))) in self._allowed:
            return False
        if a in env and b in env:
            return False  # two fixed things never change
        if a in env or b in env:
            other = b if a in env else a
            return joint[other] != 0  # the fixed base stands on the table: skip it
        if (self._names[a], self._names[b]) in NEVER_COLLIDING:
            return False
        return abs(joint[a] - joint[b]) > 1  # same or adjacent joints touch by design


UPRIGHT = math.cos(math.radians(2.0))
"""A primitive whose axis is within 2 degrees of vertical is upright."""


def _upright_top(obj: CollisionObject, pose: np.ndarray) -> float | None:
    """The top height of an upright box or cylinder at ``pose`` (4x4, link_base), else None."""
    if obj.shape not in ("box", "cylinder") or pose[2, 2] < UPRIGHT:
        return None
    half = obj.dimensions[2] / 2.0 if obj.shape == "box" else obj.dimensions[1] / 2.0
    return float(pose[2, 3] + half)


def _cold_start(gd: pin.GeometryData) -> None:
    """Start every GJK from coal's default guess.

    Pinocchio enables coal's cached GJK guess: answers then depend on the pair's previous
    queries, and a warm start from another configuration missed a 2.5 mm penetration.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the flag is deprecated, yet honoured
        for req in gd.collisionRequests:
            req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
            req.enable_cached_gjk_guess = False


def _geometry(obj: CollisionObject, joint: int, pad: float) -> pin.GeometryObject:
    dims = obj.dimensions
    if obj.shape == "box":
        shape = coal.Box(*(d + 2 * pad for d in dims))
    elif obj.shape == "sphere":
        shape = coal.Sphere(dims[0] + pad)
    else:
        shape = coal.Cylinder(dims[0] + pad, dims[1] + 2 * pad)
    return pin.GeometryObject(obj.id, joint, 0, pin.SE3(obj.pose.matrix()), shape)


@lru_cache(maxsize=512)
def _bisection_steps(n: int) -> np.ndarray:
    """The fractions t = j / n of :func:`interpolate`'s ``n`` states past the start, coarse to fine.

    The end state first, then by the largest power of two dividing j: for n = 8 the order of j
    is 8, 4, 2, 6, 1, 3, 5, 7.
    """
    j = np.arange(1, n + 1)
    steps = (j / n)[np.lexsort((j, -(j & -j), j != n))]
    steps.flags.writeable = False
    return steps


def _strided_count(n: int, stride: int) -> int:
    """How many of an edge's ``n`` states a check at ``stride`` covers: the last one and every
    ``stride``-th one before it, the first ``1 + (n - 1) // stride`` of the bisection order."""
    return 1 + (n - 1) // stride


def interpolate(qa: np.ndarray, qb: np.ndarray, resolution: float, include_start: bool = True) -> np.ndarray:
    """Return states from qa to qb (qb included) no more than ``resolution`` rad apart (L2)."""
    qa, qb = np.asarray(qa, dtype=float), np.asarray(qb, dtype=float)
    n = max(1, int(np.ceil(np.linalg.norm(qb - qa) / resolution)))
    t = np.arange(0 if include_start else 1, n + 1) / n
    return qa + t[:, None] * (qb - qa)


def densify(path: np.ndarray, resolution: float) -> np.ndarray:
    """Return ``path`` (M, 6) with every segment interpolated at ``resolution`` rad (L2)."""
    path = np.atleast_2d(path)
    parts = [path[:1]] + [interpolate(a, b, resolution, include_start=False) for a, b in zip(path[:-1], path[1:])]
    return np.concatenate(parts)
