"""Contact tests of placed hands: antipodal, one-sided, edge pairs, patch length (GPD's antipodal.cpp, extended).

Input: the closing-region points of each hand as flat entries (row, point),
in the hand frame (y re-centred between the contacts), with each point's
normal along the closing axis and along the table's up.  Every test is a
per-row count, sum, minimum or maximum over a subset of the entries; on the
sparse closing regions that is about ten times less work than masks over
(hands x cloud points).

Per hand, each side's *band* holds the points within ``contact_band`` of the
extreme along the closing axis.  A side is

* **seen** when at least ``min_contacts`` band points have their outward
  normal inside the friction cone (GPD: both sides seen);
* **an edge** (``one_sided``) when its band points do not contradict a face
  there: a single view sees a box's far face only as the edge of its top;
* **an edge of an upward face** (``edge_pairs``): for a body standing on the
  table, an observed top face's boundary extruded down to the table bounds
  the body, so the walls hidden edge-on from the camera are there.

The antipodal quality is full for two seen sides and reduced otherwise
(``ONE_SIDED_QUALITY``, ``EDGE_PAIR_QUALITY``), so grasps with seen contacts rank first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frida_bt.backends.grasping.config import GraspConfig

ONE_SIDED_QUALITY = 0.5
"""Antipodal quality factor of grasps with one contact side unseen, scaled down further by how much
that side's visible edge already bulges outward (``_outward``): a box's far face ends at the edge of
its top, but a sphere's far side goes on below the visible horizon, so such a hand's width is
short and the hand sits off centre.  In sim, apples taken by a one-sided top-1 at a flat half
quality were not lifted in 3 of 5 trials; with these grasps demoted, the top grasps held 12/12."""
EDGE_PAIR_QUALITY = 0.1
"""Antipodal quality of grasps whose two sides are both edges of an upward face: below one-sided
ones (typically ``ONE_SIDED_QUALITY`` times 0.3-0.4), so grasps with a seen contact rank first."""
EDGE_INWARD = 0.1
"""Largest inward normal component along the closing axis of an edge point (normal noise), unitless."""
EDGE_SPAN = 0.5
"""Each side of an edge pair spans at least this fraction of the top face's extent along the edge:
an edge within about 15 deg of square to the closing axis, with a 5 mm contact band."""


@dataclass(frozen=True, eq=False)
class Entries:
    """The closing-region points of R hands, flattened (arrays of length K, rows sorted)."""

    row: np.ndarray
    x: np.ndarray
    y: np.ndarray
    """Along the closing axis, from the middle between the extremes, metres."""
    z: np.ndarray
    n_y: np.ndarray
    """The point's outward normal along the hand's closing axis."""
    n_up: np.ndarray
    """The point's outward normal along the table's up."""
    rows: int


@dataclass(frozen=True, eq=False)
class Contacts:
    """Per hand (arrays of length R)."""

    quality: np.ndarray
    contact_z: np.ndarray
    contact_x: np.ndarray
    width: np.ndarray
    """Distance between the two bands' mean positions along the closing axis, metres."""
    enough: np.ndarray


def evaluate(e: Entries, width: np.ndarray, local_up: np.ndarray, standing: bool, config: GraspConfig,
             low: bool = False) -> Contacts:
    """Run the contact tests of R hands.

    Args:
        e: the hands' closing-region points.
        width: (R,) the extent of each closing region along the closing axis, metres.
        local_up: (R, 3) the table's up in each hand's frame.
        standing: whether the object stands on the table (edge pairs need it).
        config: friction cone, contacts, band, patch length, modes.
        low: the hands hold a low body down to the table (the low grip, ``filters._closing``): a
            seen patch need only span ``low_grip_patch``, and a shorter one may be the edge of its top face.
    """
    cone = np.cos(config.friction_cone)
    half = width[e.row] / 2.0
    band_l, band_r = e.y <= -half + config.contact_band, e.y >= half - config.contact_band
    # Signed: the normals are outward, so the left patch must face -y and the right one +y.
    left, right = band_l & (e.n_y <= -cone), band_r & (e.n_y >= cone)
    fit_l, fit_r = _count(e, left) >= config.min_contacts, _count(e, right) >= config.min_contacts
    two = fit_l & fit_r
    enough, factor, pair = two.copy(), np.ones(e.rows), np.zeros(e.rows, dtype=bool)
    out_l, out_r = _mean(e, band_l, np.clip(-e.n_y, 0.0, 1.0)), _mean(e, band_r, np.clip(e.n_y, 0.0, 1.0))
    if config.one_sided:
        one, left, right = _one_sided(e, (band_l, band_r), (left, right), (fit_l, fit_r), config)
        bulge = np.where(~fit_l, out_l, np.where(~fit_r, out_r, 0.0))
        factor = np.where(one, ONE_SIDED_QUALITY * np.clip(1.0 - bulge / cone, 0.0, 1.0), factor)
        enough |= one
    # A seen patch must reach down the pads (``_upright_span``); one that does not is a rim or
    # the edge of a top face, whose normals lean outward.
    patch = config.low_grip_patch if low else config.min_patch
    short = (fit_l & (_upright_span(e, left, local_up) < patch)) | (fit_r & (_upright_span(e, right, local_up) < patch))
    if config.edge_pairs and standing:
        edge_l, edge_r, pair = _edge_pairs(e, band_l, band_r, local_up, cone, config)
        # A low body's top seen from above: a short seen patch may be such an edge.
        pair &= ~enough | (short if low else False)
        left, right = np.where(pair[e.row], edge_l, left), np.where(pair[e.row], edge_r, right)
        lean = np.clip(1.0 - out_l / cone, 0.0, 1.0) * np.clip(1.0 - out_r / cone, 0.0, 1.0)
        factor = np.where(pair, EDGE_PAIR_QUALITY * lean, factor)
        enough |= pair
    contacts = left | right
    aligned = np.clip((np.abs(e.n_y) - cone) / (1.0 - cone), 0.0, 1.0)
    quality = _mean(e, contacts, aligned)
    # An edge pair has no contact normal in the cone at all: its quality is the factor alone.
    quality = np.where(two & ~pair, quality, factor * np.where(pair, 1.0, quality))
    enough &= _facing(e, left, right, width, config.friction_cone)
    enough &= pair | ~short
    contact_width = np.minimum(_mean(e, band_r, e.y) - _mean(e, band_l, e.y), width)
    return Contacts(quality=quality, contact_z=_mean(e, contacts, e.z), contact_x=_mean(e, contacts, e.x),
                    width=contact_width, enough=enough)


def _one_sided(e: Entries, bands: tuple[np.ndarray, np.ndarray], seen: tuple[np.ndarray, np.ndarray],
               fit: tuple[np.ndarray, np.ndarray], config: GraspConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (one (R,), left (K,), right (K,)): one side seen, the other an edge that does not contradict it.

    A far-side point whose normal faces into the grasp contradicts the face; an
    unseen side's contacts are all its band points.
    """
    (band_l, band_r), (left, right), (fit_l, fit_r) = bands, seen, fit
    edge_l = _count(e, band_l & (e.n_y <= 0.0)) >= config.min_contacts
    edge_r = _count(e, band_r & (e.n_y >= 0.0)) >= config.min_contacts
    one = ~(fit_l & fit_r) & ((fit_l & edge_r) | (fit_r & edge_l))
    left = np.where((fit_l | ~edge_l)[e.row], left, band_l)
    right = np.where((fit_r | ~edge_r)[e.row], right, band_r)
    return one, left, right


def _edge_pairs(e: Entries, band_l: np.ndarray, band_r: np.ndarray, local_up: np.ndarray, cone: float,
                config: GraspConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (left (K,), right (K,), pair (R,)): both bands on an upward face's boundary.

    A band point is such an edge when its face is within the friction cone of
    the table's normal and its normal does not face into the grasp (which would
    contradict a wall).  Each side's edge must run across the closing axis:
    along the edge direction (up x y in the hand frame: hand x for a top-down
    hand, the approach for a frontal one) it spans at least ``EDGE_SPAN`` of
    the upward face's extent in the closing region.  An edge tilted by t spans
    only ``contact_band / tan(t)`` of it, and a hand across a corner of the top
    has two short, perpendicular edges whose hidden walls do not oppose each other.
    """
    t = np.stack([-local_up[:, 2], local_up[:, 0]], axis=1)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-9)
    upward = e.n_up >= cone
    along = t[e.row, 0] * e.x + t[e.row, 1] * e.z
    extent = _span(e, upward, along)
    edge_l = band_l & upward & (e.n_y <= EDGE_INWARD)
    edge_r = band_r & upward & (e.n_y >= -EDGE_INWARD)
    pair = np.ones(e.rows, dtype=bool)
    for side in (edge_l, edge_r):
        pair &= (_count(e, side) >= config.min_contacts) & (_span(e, side, along) >= EDGE_SPAN * extent)
    return edge_l, edge_r, pair


def _upright_span(e: Entries, side: np.ndarray, local_up: np.ndarray) -> np.ndarray:
    """Return (R,) how far a contact patch reaches along the pads' most vertical direction, metres.

    A seen contact that spans only a few millimetres vertically is a rim or an
    edge at the top of the body (a mug's rim, the top of its handle): the pads
    pivot on it and the object is not lifted (9 of 30 mug trials).  A pad's
    contact on a wall, a can's side or a ball reaches down it.  Hands closing
    within 30 deg of vertical (pads about level) have no such direction: +inf.
    """
    v = local_up[:, [0, 2]]
    norm = np.linalg.norm(v, axis=1)
    v = v / np.maximum(norm, 1e-9)[:, None]
    span = _span(e, side, v[e.row, 0] * e.x + v[e.row, 1] * e.z)
    return np.where(norm >= 0.5, span, np.inf)


def _facing(e: Entries, left: np.ndarray, right: np.ndarray, width: np.ndarray, cone: float) -> np.ndarray:
    """Return whether the two contact patches face each other: their centroids differ mostly along y."""
    dz = _mean(e, left, e.z) - _mean(e, right, e.z)
    dx = _mean(e, left, e.x) - _mean(e, right, e.x)
    return np.hypot(dz, dx) <= np.tan(cone) * np.maximum(width, 0.01)


def _count(e: Entries, mask: np.ndarray) -> np.ndarray:
    return np.bincount(e.row[mask], minlength=e.rows)


def _mean(e: Entries, mask: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Return (R,) the mean of ``values`` over ``mask`` per row (0 for an empty row)."""
    total = np.bincount(e.row[mask], weights=values[mask], minlength=e.rows)
    return total / np.maximum(_count(e, mask), 1)


def _span(e: Entries, mask: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Return (R,) max - min of ``values`` over ``mask`` per row (0 for an empty row)."""
    lo, hi = row_extremes(e.row[mask], values[mask], e.rows)
    return hi - lo


def row_extremes(row: np.ndarray, values: np.ndarray, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (rows,) per-row min and max of ``values`` over entries of sorted ``row`` (0, 0 if none)."""
    lo, hi = np.zeros(rows), np.zeros(rows)
    if len(row):
        starts = np.flatnonzero(np.r_[True, row[1:] != row[:-1]])  # rows are sorted: one segment each
        lo[row[starts]] = np.minimum.reduceat(values, starts)
        hi[row[starts]] = np.maximum.reduceat(values, starts)
    return lo, hi
