"""Geometric filters on placed hands (GPD step 5 and its antipodal test).

For each candidate that the hand search placed, exactly (no bins):

* the **closing region** (between the open pads, from the knuckle stop to the
  tips) holds object points and no other object's points; the hand is
  **re-centred** on them, as the self-centring gripper will end up;
* the re-centred hand touches no point (the same bands as the search);
* the object **width** across the pads is within [min_aperture, max_aperture];
* **antipodal**: on each side at least ``min_contacts`` points lie within
  ``contact_band`` of the extreme along the closing axis with their normal
  inside the friction cone about that axis (GPD's antipodal.cpp: 20 deg, 6);
* no corner of the hand boxes (with the tips where they end up when closed
  on that width) is below the table plane plus ``table_clearance``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frida_bt.backends.grasping.candidates import local_coords
from frida_bt.backends.grasping.config import GraspConfig
from frida_bt.backends.grasping.frames import signed_height
from frida_bt.backends.grasping.hand import HandGeometry


SWEEP_MARGIN = 0.003
"""Extra back-off beyond what the closing tips need, metres."""
ONE_SIDED_QUALITY = 0.5
"""Antipodal quality factor of grasps with one contact side unseen, scaled down further by how much
that side's visible edge already bulges outward (``_bulge``): a box's far face ends at the edge of
its top, but a sphere's far side goes on below the visible horizon, so such a hand's width is
short and the hand sits off centre.  In sim, apples taken by a one-sided top-1 at a flat half
quality were not lifted in 3 of 5 trials; with these grasps demoted, the top grasps held 12/12."""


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
    retreat: np.ndarray
    """How far the hand must back off along the approach so that the closing tips miss
    the points beside the grasped part (0 when they already do), metres."""
    """Lowest hand corner above the table plane, metres."""


def check(rot: np.ndarray, origins: np.ndarray, centre: np.ndarray, depth: np.ndarray,
          cloud: np.ndarray, normals: np.ndarray, is_object: np.ndarray,
          plane: tuple[float, float, float, float], hand: HandGeometry, config: GraspConfig,
          local: tuple[np.ndarray, ...] | None = None) -> Checked:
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
    """
    if len(rot) == 0:
        empty = np.zeros(0)
        return Checked(np.zeros(0, dtype=bool), empty, empty, empty, empty, empty, empty, empty)
    x, y, z = local if local is not None else local_coords(cloud, origins, rot)
    y = y - centre[:, None]
    z = z - depth[:, None]
    half_open = hand.opening / 2.0
    between = (np.abs(x) < hand.finger_half_x) & (z >= hand.palm_z) & (z <= hand.tip_open)
    closing = between & (np.abs(y) < half_open)
    foreign = (closing & ~is_object[None, :]).any(axis=1)
    closing &= is_object[None, :]
    y_lo = np.where(closing, y, np.inf).min(axis=1)
    y_hi = np.where(closing, y, -np.inf).max(axis=1)
    has = np.isfinite(y_lo)
    y_lo, y_hi = np.where(has, y_lo, 0.0), np.where(has, y_hi, 0.0)  # rows without material: no inf - inf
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
    n_y = np.einsum("nk,ck->cn", normals.astype(np.float32), rot[rows, :, 1].astype(np.float32))
    anti, cz, cx = (np.zeros(len(rot)) for _ in range(3))
    a_r, z_r, x_r, enough = _antipodal(closing[rows], xs, ys, zs, n_y, width[rows], config)
    anti[rows], cz[rows], cx[rows] = a_r, z_r, x_r
    contact_width = width.copy()
    contact_width[rows] = _contact_width(closing[rows], ys, width[rows], config.contact_band)
    ok[rows] = alive & enough
    centre_out = centre + mid
    gap = _table_gap(rot, origins, centre_out, depth, width, plane, hand)
    ok &= gap >= config.table_clearance
    return Checked(valid=ok, centre=centre_out, width=contact_width, antipodal=anti, contact_z=cz, contact_x=cx,
                   table_gap=gap, retreat=retreat)


def _collides(x: np.ndarray, y: np.ndarray, z: np.ndarray, hand: HandGeometry) -> np.ndarray:
    """Return (C,) whether any point lies inside a hand band (open fingers, knuckles, base)."""
    ay = np.abs(y)
    hit = np.zeros(x.shape[0], dtype=bool)
    for half_x, y_lo, y_hi, front in hand.profiles():
        band = (np.abs(x) < half_x) & (ay >= y_lo) & (ay < y_hi) & (z <= front)
        hit |= band.any(axis=1)
    return hit


def _contact_width(closing: np.ndarray, y: np.ndarray, extent: np.ndarray, band: float) -> np.ndarray:
    """Return the width between the two contact bands' mean y (C,), metres.

    The extremes of noisy points overstate the width by a few noise sigmas;
    the means of the points within ``band`` of each extreme sit on the surfaces.
    """
    half = extent[:, None] / 2.0
    left = closing & (y <= -half + band)
    right = closing & (y >= half - band)
    mean_l = np.where(left, y, 0.0).sum(axis=1) / np.maximum(left.sum(axis=1), 1)
    mean_r = np.where(right, y, 0.0).sum(axis=1) / np.maximum(right.sum(axis=1), 1)
    return np.minimum(mean_r - mean_l, extent)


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


def _antipodal(closing: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray, n_y: np.ndarray,
               width: np.ndarray, config: GraspConfig) -> tuple[np.ndarray, ...]:
    """Count viable contacts per side; return (quality, contact z, contact x, enough).

    Two-sided (GPD): both bands hold ``min_contacts`` points whose outward
    normals lie in the friction cone about -y (left) and +y (right).  With
    ``one_sided``, a band may instead hold ``min_contacts`` points of any normal
    (a single view sees a box's far face only as the edge of its top face),
    provided the other band is viable and the patches face each other; such
    grasps get ``ONE_SIDED_QUALITY`` of the antipodal quality, so two-sided ones rank first.
    """
    cone = np.cos(config.friction_cone)
    half = width[:, None] / 2.0
    # Signed: the normals are outward, so the left patch must face -y and the
    # right one +y (with |cos| a single noisy face would pass as both sides).
    band_l = closing & (y <= -half + config.contact_band)
    band_r = closing & (y >= half - config.contact_band)
    left, right = band_l & (n_y <= -cone), band_r & (n_y >= cone)
    n_left, n_right = left.sum(axis=1), right.sum(axis=1)
    two = (n_left >= config.min_contacts) & (n_right >= config.min_contacts)
    enough = two
    bulge = np.zeros(len(width))
    if config.one_sided:
        inward = 0.0  # a far-side point whose normal faces into the grasp contradicts the face
        seen_l = (band_l & (n_y <= inward)).sum(axis=1) >= config.min_contacts
        seen_r = (band_r & (n_y >= -inward)).sum(axis=1) >= config.min_contacts
        enough = two | ((n_left >= config.min_contacts) & seen_r) | ((n_right >= config.min_contacts) & seen_l)
        left = np.where(((n_left >= config.min_contacts) | ~seen_l)[:, None], left, band_l)
        right = np.where(((n_right >= config.min_contacts) | ~seen_r)[:, None], right, band_r)
        bulge = _bulge(band_l, band_r, n_y, n_left < config.min_contacts, n_right < config.min_contacts)
    contacts = left | right
    total = np.maximum(contacts.sum(axis=1), 1)
    aligned = (np.abs(n_y) - cone) / (1.0 - cone)
    quality = np.where(contacts, np.clip(aligned, 0.0, 1.0), 0.0).sum(axis=1) / total
    quality = np.where(two, quality, ONE_SIDED_QUALITY * np.clip(1.0 - bulge / cone, 0.0, 1.0) * quality)
    cz = np.where(contacts, z, 0.0).sum(axis=1) / total
    cx = np.where(contacts, x, 0.0).sum(axis=1) / total
    enough &= _facing(left, right, x, z, width, config.friction_cone)
    return quality, cz, cx, enough


def _bulge(band_l: np.ndarray, band_r: np.ndarray, n_y: np.ndarray, far_l: np.ndarray, far_r: np.ndarray
           ) -> np.ndarray:
    """Return (C,) the mean outward normal component along the closing axis on the unseen side's band.

    A box's far face shows only as the edge of its top (normals across the
    closing axis: about 0), and the edge is where the face is; a sphere's far
    side shows as its horizon, whose normals already lean outward (about 0.5):
    the surface goes on bulging out of view, so the width is short.
    """
    out_l = np.where(band_l, np.clip(-n_y, 0.0, 1.0), 0.0).sum(axis=1) / np.maximum(band_l.sum(axis=1), 1)
    out_r = np.where(band_r, np.clip(n_y, 0.0, 1.0), 0.0).sum(axis=1) / np.maximum(band_r.sum(axis=1), 1)
    return np.where(far_l, out_l, np.where(far_r, out_r, 0.0))


def _facing(left: np.ndarray, right: np.ndarray, x: np.ndarray, z: np.ndarray, width: np.ndarray,
            cone: float) -> np.ndarray:
    """Return whether the two contact patches face each other: their centroids differ mostly along y."""
    n_l, n_r = np.maximum(left.sum(axis=1), 1), np.maximum(right.sum(axis=1), 1)
    dz = np.where(left, z, 0.0).sum(axis=1) / n_l - np.where(right, z, 0.0).sum(axis=1) / n_r
    dx = np.where(left, x, 0.0).sum(axis=1) / n_l - np.where(right, x, 0.0).sum(axis=1) / n_r
    return np.hypot(dz, dx) <= np.tan(cone) * np.maximum(width, 0.01)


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
