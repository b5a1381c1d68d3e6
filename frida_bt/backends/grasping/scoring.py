"""Grasp score and ranking (replaces GPD's CNN step; the score is kept, never thrown away).

``score = sum_k w_k q_k / sum_k w_k`` over six terms, each in [0, 1]:

* ``antipodal``: mean |cos| between the contact normals and the closing axis,
  rescaled so the friction-cone edge is 0 and perfect opposition is 1;
* ``centring``: the contacts' centroid relative to the pads -- 1 at the pad
  middle along the approach and on the finger centre line, 0 at a pad edge;
* ``approach``: how close the approach is to the config's direction, 1 on it,
  0 at ``max_angle``;
* ``clearance``: half the lateral room left by the open fingers
  ((opening - width) / opening) and half the table clearance (saturating at 2 cm);
* ``balance``: how close the grasp is to the object's centre of mass, seen
  from above: 1 on the vertical line through the cluster's centroid, 0 at
  ``BALANCE_RANGE`` from it (a mug taken by its handle twists out of the pads);
* ``reach``: an IK reachability value when a reach function is given
  (``GpdGrasping(reach=...)``), else a proxy: approaches from the arm's side
  and from above are easy (0.5 * (1 + a . r) scaled by 1 - max(0, a_z), with
  ``a`` the approach and ``r`` the horizontal direction from the arm base to
  the grasp), and grasps beyond ``REACH_MAX`` of the shoulder score 0.

Weights come from the config (``scoring.weights``).  Near-duplicates (closer
than ``min_separation`` and ``min_separation_angle`` to a better grasp) are
dropped, as GPD clusters its output, so the top-k are distinct grasps.
"""

from __future__ import annotations

import numpy as np

from frida_bt.backends.grasping.config import GraspConfig, approach_directions
from frida_bt.backends.grasping.filters import Checked
from frida_bt.backends.grasping.hand import HandGeometry

SHOULDER = np.array([0.0, 0.0, 0.267])
"""xArm6 joint2 axis height above link_base, metres."""
REACH_MAX = 0.70
"""Beyond this distance from the shoulder the xArm6 cannot place its TCP, metres."""

BALANCE_RANGE = 0.05
"""Horizontal distance from the centroid at which the balance term reaches 0, metres."""

TERMS = ("antipodal", "centring", "approach", "clearance", "balance", "reach")


def score_terms(rot: np.ndarray, positions: np.ndarray, checked: Checked, hand: HandGeometry,
                config: GraspConfig, centroid: np.ndarray) -> dict[str, np.ndarray]:
    """Return each score term (C,) of placed, filtered grasps; ``centroid`` is the object's, link_base."""
    pad_top = hand.tip_open - 0.045
    pad_mid, pad_half = 0.5 * (pad_top + hand.tip_open), 0.5 * (hand.tip_open - pad_top)
    along = 1.0 - np.abs(checked.contact_z - pad_mid) / pad_half
    across = 1.0 - np.abs(checked.contact_x) / hand.finger_half_x
    wanted = approach_directions(config, positions)
    cos = np.einsum("ij,ij->i", rot[:, :, 2], wanted)
    cos_max = np.cos(config.max_angle)
    room = (hand.opening - checked.width) / hand.opening
    table = np.minimum(checked.table_gap / 0.02, 1.0)
    return {
        "antipodal": checked.antipodal,
        "centring": np.clip(along, 0.0, 1.0) * np.clip(across, 0.0, 1.0),
        "approach": np.clip((cos - cos_max) / max(1e-9, 1.0 - cos_max), 0.0, 1.0),
        "clearance": np.clip(0.5 * room + 0.5 * table, 0.0, 1.0),
        "balance": np.clip(1.0 - np.linalg.norm(positions[:, :2] - centroid[:2], axis=1) / BALANCE_RANGE, 0.0, 1.0),
        "reach": reach_proxy(rot[:, :, 2], positions),
    }


def reach_proxy(approach: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Return a cheap reachability value in [0, 1] (see the module docstring)."""
    radial = positions[:, :2] / np.maximum(np.linalg.norm(positions[:, :2], axis=1, keepdims=True), 1e-9)
    facing = 0.5 * (1.0 + np.einsum("ij,ij->i", approach[:, :2], radial))
    from_below = np.maximum(approach[:, 2], 0.0)
    inside = np.linalg.norm(positions - SHOULDER, axis=1) <= REACH_MAX
    return np.clip(facing * (1.0 - from_below), 0.0, 1.0) * inside


def combine(terms: dict[str, np.ndarray], config: GraspConfig) -> np.ndarray:
    """Return the weighted mean of the terms (C,)."""
    total = sum(config.weights.get(k, 0.0) for k in TERMS)
    if total <= 0.0:
        raise ValueError(f"config '{config.name}': scoring weights sum to {total}")
    return sum(config.weights.get(k, 0.0) * terms[k] for k in TERMS) / total


def rank(score: np.ndarray, positions: np.ndarray, rot: np.ndarray, limit: int, config: GraspConfig) -> np.ndarray:
    """Return the indices of at most ``limit`` distinct grasps, best first.

    Greedy suppression over the sorted list; each step is one vectorised
    comparison against the grasps kept so far.  Ties break by index, so the
    order is deterministic.
    """
    order = np.lexsort((np.arange(len(score)), -score))
    kept: list[int] = []
    cos_sep = np.cos(config.min_separation_angle)
    for i in order:
        if kept:
            k = np.asarray(kept)
            near = np.linalg.norm(positions[k] - positions[i], axis=1) < config.min_separation
            same = np.einsum("kij,ij->k", rot[k], rot[i]) >= 1.0 + 2.0 * cos_sep
            if np.any(near & same):
                continue
        kept.append(int(i))
        if len(kept) >= limit:
            break
    return np.asarray(kept, dtype=np.int64)
