"""Geometric filters on placed hands (GPD step 5 and its antipodal test).

For each candidate that the hand search placed, exactly (no bins):

* the **closing region** (between the open pads, from the knuckle stop to the
  tips) holds object points and no other object's points; the hand is
  **re-centred** on them, as the self-centring gripper will end up;
* the re-centred hand touches no point (the same bands as the search);
* the object **width** across the pads is within [min_aperture, max_aperture];
* **antipodal**: on each side at least ``min_contacts`` points lie within
  ``contact_band`` of the extreme along the closing axis with their normal
  inside the friction cone about that axis (GPD's antipodal.cpp: 20 deg, 6),
  or a side unseen in a single view is an edge (``contacts.py``);
* no corner of the hand boxes (with the tips where they end up when closed
  on that width) is below the table plane plus ``table_clearance``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frida_bt.backends.grasping import contacts
from frida_bt.backends.grasping.candidates import local_coords
from frida_bt.backends.grasping.config import GraspConfig
from frida_bt.backends.grasping.frames import signed_height
from frida_bt.backends.grasping.hand import HandGeometry


SWEEP_MARGIN = 0.003
"""Extra back-off beyond what the closing tips need, metres."""
STANDING = 0.02
"""A body whose lowest object point is within this of the table plane stands on it, metres."""


@dataclass(frozen=True, eq=False)
class Checked:
    """Filter results per candidate (arrays of length C)."""

    valid: np.ndarray
    centre: np.ndarray
    """Re-centred hand offset along the closing axis, metres."""
    width: np.ndarray
    """Object width between the two contact surfaces, metres."""
    antipodal: np.ndarray
    """Mean |cos| between contact normals and the closing axis, in [0, 1]."""
    contact_z: np.ndarray
    """Mean z of the contacts in the grasp frame (0 = pad centre), metres."""
    contact_x: np.ndarray
    table_gap: np.ndarray
    """Lowest hand corner above the table plane, metres."""
    retreat: np.ndarray
    """How far the hand must back off along the approach so that the closing tips miss
    the points beside the grasped part (0 when they already do), metres."""
    lift: np.ndarray
    """How far a hand that passes every filter but the table's must back off along the
    approach to clear the table (0 for the others), metres."""


def check(rot: np.ndarray, origins: np.ndarray, centre: np.ndarray, depth: np.ndarray,
          cloud: np.ndarray, normals: np.ndarray, is_object: np.ndarray,
          plane: tuple[float, float, float, float], hand: HandGeometry, config: GraspConfig,
          local: tuple[np.ndarray, ...] | None = None, closed_window: bool = False) -> Checked:
    """Run every filter on placed candidates.

    Args:
        rot: (C, 3, 3) hand rotations in link_base.
        origins: (C, 3) sample points.
        centre, depth: (C,) the hand search's offset along y and depth along z.
        cloud: (N, 3) collision points; ``normals`` (N, 3) their normals (object points).
        is_object: (N,) which cloud points belong to the target.
        plane: the table plane (a, b, c, d).
        hand: the hand geometry.
        config: aperture, contacts, clearances.
        local: the cloud already in the candidates' frames (from the hand search), to reuse.
        closed_window: grip where the pads end up closed (``_closing``) rather than between the open pads.
    """
    if len(rot) == 0:
        empty = np.zeros(0)
        return Checked(np.zeros(0, dtype=bool), empty, empty, empty, empty, empty, empty, empty, empty)
    x, y, z = local if local is not None else local_coords(cloud, origins, rot)
    y = y - centre[:, None]
    z = z - depth[:, None]
    closing, foreign = _closing(x, y, z, is_object, hand, closed_window)
    # The closing regions are sparse: the contact tests work on their entries only.
    r, c = np.nonzero(closing)
    has = np.bincount(r, minlength=len(rot)) > 0
    y_lo, y_hi = contacts.row_extremes(r, y[r, c], len(rot))  # 0 for rows without material: no inf - inf
    mid = 0.5 * (y_lo + y_hi)
    width = y_hi - y_lo
    ok = has & ~foreign & (width >= config.min_aperture) & (width <= config.max_aperture)
    # The point-wise tests below run only on the rows still alive: most rows
    # die on width or material, and each test is a pass over (C, N).
    rows = np.flatnonzero(ok)
    xs, ys, zs = x[rows], y[rows] - mid[rows, None], z[rows]
    retreat = np.zeros(len(rot))
    retreat[rows] = _swept(xs, ys, zs, width[rows], hand)
    alive = ~_collides(xs, ys, zs, hand) & (retreat[rows] <= 0.0)
    entries, local_up, standing = _entries(r, c, ok, rows, rot, x, y, z, mid, normals, is_object, cloud, plane)
    found = contacts.evaluate(entries, width[rows], local_up, standing, config, low=closed_window)
    anti, cz, cx = (np.zeros(len(rot)) for _ in range(3))
    anti[rows], cz[rows], cx[rows] = found.quality, found.contact_z, found.contact_x
    contact_width = width.copy()
    contact_width[rows] = found.width
    ok[rows] = alive & found.enough
    centre_out = centre + mid
    gap = _table_gap(rot, origins, centre_out, depth, width, plane, hand)
    lift = np.zeros(len(rot))
    low = ok & (gap < config.table_clearance)
    lift[low] = _lift(rot[low], gap[low], config.table_clearance, plane)
    ok &= gap >= config.table_clearance
    return Checked(valid=ok, centre=centre_out, width=contact_width, antipodal=anti, contact_z=cz, contact_x=cx,
                   table_gap=gap, retreat=retreat, lift=lift)


def _closing(x: np.ndarray, y: np.ndarray, z: np.ndarray, is_object: np.ndarray, hand: HandGeometry,
             closed_window: bool) -> tuple[np.ndarray, np.ndarray]:
    """Return the (C, N) object points in each closing region and (C,) whether another object is in it.

    The region lies between the open pads, from the knuckle stop to the open
    tips.  With ``closed_window`` it reaches on to where the tips end up closed
    on the open region's width (``HandGeometry.tip_z``): the pads slide forward
    while they close and grip the body there too.  On a low body, whose sides
    bulge out below the open tips (the tips must stop well above the table),
    the pads then close on the bulge, which the open region's width would call
    an obstacle in the tips' sweep (``_swept``).
    """
    half_open = hand.opening / 2.0
    beside = (np.abs(x) < hand.finger_half_x) & (z >= hand.palm_z) & (np.abs(y) < half_open)
    closing = beside & (z <= hand.tip_open)
    if closed_window:
        r, c = np.nonzero(closing & is_object[None, :])
        lo, hi = contacts.row_extremes(r, y[r, c], len(x))
        closing = beside & (z <= hand.tip_z(hi - lo)[:, None])
    foreign = (closing & ~is_object[None, :]).any(axis=1)
    return closing & is_object[None, :], foreign


def _entries(r: np.ndarray, c: np.ndarray, ok: np.ndarray, rows: np.ndarray, rot: np.ndarray, x: np.ndarray,
             y: np.ndarray, z: np.ndarray, mid: np.ndarray, normals: np.ndarray, is_object: np.ndarray,
             cloud: np.ndarray, plane: tuple[float, float, float, float]
             ) -> tuple[contacts.Entries, np.ndarray, bool]:
    """Return the closing-region entries of the alive rows, the table's up per hand, and whether
    the object stands on the table (``contacts.evaluate``'s first arguments)."""
    keep = ok[r]
    rk, ck = r[keep], c[keep]
    index = np.zeros(len(rot), dtype=np.int64)
    index[rows] = np.arange(len(rows))
    up = np.asarray(plane[:3], dtype=np.float64) / float(np.linalg.norm(plane[:3]))
    n = normals[ck]
    entries = contacts.Entries(row=index[rk], x=x[rk, ck].astype(np.float64), y=(y[rk, ck] - mid[rk]),
                               z=z[rk, ck].astype(np.float64), n_y=np.einsum("kj,kj->k", n, rot[rk, :, 1]),
                               n_up=n @ up, rows=len(rows))
    standing = bool(is_object.any()) and float(signed_height(cloud[is_object], plane).min()) <= STANDING
    return entries, np.einsum("cij,i->cj", rot[rows], up), standing


def _collides(x: np.ndarray, y: np.ndarray, z: np.ndarray, hand: HandGeometry) -> np.ndarray:
    """Return (C,) whether any point lies inside a hand band (open fingers, knuckles, base)."""
    ay = np.abs(y)
    hit = np.zeros(x.shape[0], dtype=bool)
    for half_x, y_lo, y_hi, front in hand.profiles():
        band = (np.abs(x) < half_x) & (ay >= y_lo) & (ay < y_hi) & (z <= front)
        hit |= band.any(axis=1)
    return hit


def _swept(x: np.ndarray, y: np.ndarray, z: np.ndarray, width: np.ndarray, hand: HandGeometry) -> np.ndarray:
    """Return (C,) how far the hand must back off so that closing on ``width`` hits no point.

    The pads slide forward while they close (``HandGeometry.tip_z``): a point
    beside the grasped part, just beyond the open tips (a bottle's shoulder under
    its neck), is hit although the open hand clears it.  0 when nothing is hit.
    """
    tip = hand.tip_z(width)[:, None]
    outer = hand.opening / 2.0 + hand.finger_thickness
    beside = (np.abs(y) > width[:, None] / 2.0 + 0.002) & (np.abs(y) < outer)
    hit = (np.abs(x) < hand.finger_half_x) & beside & (z > hand.tip_open) & (z <= tip)
    need = np.where(hit, tip - z, 0.0).max(axis=1, initial=0.0)
    return np.where(need > 0.0, need + SWEEP_MARGIN, 0.0)


def _lift(rot: np.ndarray, gap: np.ndarray, clearance: float, plane: tuple[float, float, float, float]
          ) -> np.ndarray:
    """Return (C,) the back-off along the approach that raises the lowest hand corner to ``clearance``.

    The hand search stops each hand at the table bound of its placement; the
    filters then re-centre it on the object's extremes, and along a tilted
    closing axis (a top-down hand up to 30 deg off vertical) that lowers one
    finger by a few millimetres.  Backing off by the shortfall keeps the grasp
    (a shallower bite on a low body) instead of losing it.  0 where backing off
    does not raise the hand (an approach nearly parallel to the table).
    """
    up = np.asarray(plane[:3], dtype=np.float64) / float(np.linalg.norm(plane[:3]))
    down = -(rot[:, :, 2] @ up)  # how fast pushing along the approach lowers the hand
    need = (clearance - gap) / np.maximum(down, 1e-9) + SWEEP_MARGIN
    return np.where(down > 0.2, need, 0.0)


def _table_gap(rot: np.ndarray, origins: np.ndarray, centre: np.ndarray, depth: np.ndarray,
               width: np.ndarray, plane: tuple[float, float, float, float], hand: HandGeometry) -> np.ndarray:
    """Return (C,) the lowest hand-box corner's height above the plane, tips closed on ``width``."""
    corners = hand.box_corners(tip=hand.tip_open)
    tip = hand.tip_z(width)
    # Finger-box corners at the tip (z == tip_open) move to where the tips end up closed.
    at_tip = np.isclose(corners[:, 2], hand.tip_open)
    local = np.broadcast_to(corners, (len(rot),) + corners.shape).copy()
    local[:, at_tip, 2] = tip[:, None]
    local[:, :, 1] += centre[:, None]
    local[:, :, 2] += depth[:, None]
    world = origins[:, None, :] + np.einsum("cij,cbj->cbi", rot, local)
    heights = signed_height(world.reshape(-1, 3), plane).reshape(len(rot), -1)
    return heights.min(axis=1)
