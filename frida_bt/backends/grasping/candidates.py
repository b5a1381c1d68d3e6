"""Hand candidates: rotations about the Darboux frame, finger placements, depth (GPD step 4).

A candidate is a hand rotation ``R`` (columns: x, y = closing axis, z =
approach, in link_base) at a sample point.  The hand search then places the
hand centre along the closing axis (``num_finger_placements`` offsets, as
GPD's finger placements) and pushes it along the approach until something
would touch the knuckle stop, a finger tip or the gripper base (GPD's
``deepen_hand``), all in numpy over every candidate at once:

1. every cloud point is expressed in every candidate's frame, sample at the origin;
2. along the closing axis the points are binned (``BIN`` wide) per x-slab
   (the fingers' and the base's), keeping the nearest z per bin;
3. each hand part is a band of bins (see ``HandGeometry.profiles``); the
   minimum over a band bounds the depth: d <= z_min - front - margin, and the
   table plane bounds it in closed form (every hand corner stays above it);
4. placements with material between the fingers at that depth are valid; the
   one holding material over most of the opening is kept (GPD keeps the middle
   valid one; the middle of the best ones here, see ``_best_placement``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frida_bt.backends.grasping.config import GraspConfig, approach_directions
from frida_bt.backends.grasping.frames import SurfaceFrames
from frida_bt.backends.grasping.hand import HandGeometry

BIN = 0.0025
"""Bin width along the closing axis, metres (the hand-search resolution)."""
Plane = tuple[float, float, float, float]


@dataclass(frozen=True, eq=False)
class Candidates:
    """Hand rotations at samples: ``sample`` (C,) indices into the frames, ``rotation`` (C, 3, 3)."""

    sample: np.ndarray
    rotation: np.ndarray

    def take(self, keep: np.ndarray) -> Candidates:
        """Return the candidates selected by a boolean mask or an index array."""
        return Candidates(self.sample[keep], self.rotation[keep])


def hand_rotations(frames: SurfaceFrames, config: GraspConfig) -> Candidates:
    """Return the hand rotations of every sample, before any filter.

    About the curvature axis: angles over [-pi/2, pi/2) as GPD, approach
    -(cos t n + sin t b), closing cos t b - sin t n.  About the normal:
    approach -n, closing cos t b + sin t a over (0, pi) (t = 0 is already in
    the first family).
    """
    n, b, a = frames.normal, frames.binormal, frames.axis
    count = config.num_orientations
    zs, ys = [], []
    if "curvature" in config.hand_axes:
        for t in -np.pi / 2 + np.pi * np.arange(count) / count:
            zs.append(-(np.cos(t) * n + np.sin(t) * b))
            ys.append(np.cos(t) * b - np.sin(t) * n)
    if "normal" in config.hand_axes:
        start = 1 if "curvature" in config.hand_axes else 0
        for t in np.pi * np.arange(start, count) / count:
            zs.append(-n)
            ys.append(np.cos(t) * b + np.sin(t) * a)
    if "axis" in config.hand_axes:
        # Along the curvature axis, both ways: a side sample of an upright cylinder
        # (a mug, a cup) then yields top-down hands closing across its body, not
        # only the chords that rotations about its horizontal normal give.
        # Half the orientations: the hand search slides each hand along its closing
        # axis anyway, and this family doubles the top config's candidates.
        half = max(1, count // 2)
        for sign in (-1.0, 1.0):
            for t in np.pi * np.arange(half) / half:
                zs.append(np.broadcast_to(sign * a, a.shape))
                ys.append(np.cos(t) * n + np.sin(t) * b)
    z = np.stack(zs, axis=1).reshape(-1, 3)
    y = np.stack(ys, axis=1).reshape(-1, 3)
    rot = np.stack([np.cross(y, z), y, z], axis=-1)
    sample = np.repeat(np.arange(len(n)), len(zs))
    return Candidates(sample=sample, rotation=rot)


def approach_filter(cands: Candidates, frames: SurfaceFrames, config: GraspConfig) -> np.ndarray:
    """Return the mask of candidates whose approach is within ``max_angle`` of the config's."""
    wanted = approach_directions(config, frames.points[cands.sample])
    cos = np.einsum("ij,ij->i", cands.rotation[:, :, 2], wanted)
    return cos >= np.cos(config.max_angle)


def local_coords(cloud: np.ndarray, origins: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, ...]:
    """Return the cloud's (x, y, z) in every candidate frame, each (C, N) float32, metres.

    Written as three broadcast multiply-adds rather than a matrix product: with
    an inner dimension of 3 the product is memory-bound, and multi-threaded
    BLAS on a busy machine was measured 50x slower than this single pass.
    """
    rel = np.ascontiguousarray(cloud, dtype=np.float32)
    out = []
    for k in range(3):
        axis = rot[:, :, k].astype(np.float32)
        off = np.einsum("ij,ij->i", rot[:, :, k], origins).astype(np.float32)
        v = axis[:, 0:1] * rel[:, 0]
        v += axis[:, 1:2] * rel[:, 1]
        v += axis[:, 2:3] * rel[:, 2]
        v -= off[:, None]
        out.append(v)
    return tuple(out)


def search_local(local: tuple[np.ndarray, ...], rot: np.ndarray, origins: np.ndarray, plane: Plane,
                 hand: HandGeometry, config: GraspConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Find, per candidate, a collision-free finger placement and the deepest safe depth.

    Args:
        local: the cloud (every point the hand must not touch: the object and other
            objects, not the table) in each candidate's frame, from :func:`local_coords`.
        rot: (C, 3, 3) the candidates' rotations; ``origins`` (C, 3) their sample points.
        plane: the table plane (a, b, c, d); the hand stops ``table_clearance`` above it.
        hand: the hand geometry.
        config: placements, margins.

    Returns:
        (valid, centre, depth): per candidate, whether a placement was found, the hand
        centre's offset along the closing axis and the depth along the approach, metres.
    """
    offsets = _placements(hand, config)
    reach = np.abs(offsets).max() + hand.profiles()[:, 2].max()
    nbins = int(np.ceil(2 * reach / BIN))
    slabs = (hand.finger_half_x, hand.base_half_x)
    zmin = _bin_min(local, slabs, reach, nbins)  # (C, 2, B+1)
    bounds = []
    for half_x, y_lo, y_hi, front in hand.profiles():
        s = slabs.index(half_x) if half_x in slabs else 0
        m = _band_min(zmin[:, s], offsets, y_lo, y_hi, reach)
        bounds.append(m - front)
    bounds = np.stack(bounds, axis=0)  # (R, C, P)
    d = np.minimum(bounds.min(axis=0) - config.depth_margin, _plane_bound(rot, origins, offsets, plane, hand,
                                                                           config.table_clearance))
    gap = bounds[1] + hand.palm_z  # nearest point between the fingers, z in the sample frame
    ok = np.isfinite(d) & (gap - d <= hand.tip_open - config.min_bite)
    support = _support(zmin[:, 0], offsets, d, hand, reach)
    return _best_placement(ok, support, offsets, d)


def _support(zmin: np.ndarray, offsets: np.ndarray, depth: np.ndarray, hand: HandGeometry, reach: float
             ) -> np.ndarray:
    """Return (C, P) how many closing-axis bins between the open pads hold material at each placement.

    A bin holds material when its nearest point (finger slab) is above the tips
    at that placement's depth.  This is the closing region's point support: a
    hand across a cup's body holds both walls and all between, one straddling
    the near wall holds only the wall.
    """
    nbins = zmin.shape[1] - 1
    half = hand.opening / 2.0
    start = np.clip(np.floor((offsets - half + reach) / BIN), 0, nbins).astype(np.int64)
    end = np.clip(np.ceil((offsets + half + reach) / BIN), 0, nbins).astype(np.int64)
    out = np.zeros(depth.shape)
    finite = np.where(np.isfinite(depth), depth, -np.inf)
    for p in range(len(offsets)):
        filled = zmin[:, start[p]:end[p]] <= (finite[:, p] + hand.tip_open)[:, None]
        out[:, p] = filled.sum(axis=1)
    return out


def _plane_bound(rot: np.ndarray, origins: np.ndarray, offsets: np.ndarray, plane: Plane, hand: HandGeometry,
                 clearance: float) -> np.ndarray:
    """Return (C, P) the deepest push that keeps every hand corner ``clearance`` above the plane.

    A corner's height is linear in the placement c and the depth d, so the bound
    is closed-form; the tips are taken fully closed (the farthest they reach).
    """
    normal = np.asarray(plane[:3], dtype=np.float64)
    scale = float(np.linalg.norm(normal))
    normal = normal / scale
    corners = hand.box_corners()
    h0 = origins @ normal + plane[3] / scale
    up = np.einsum("cij,i->cj", rot, normal)  # the plane normal in each hand frame
    lowest = (corners @ up.T).min(axis=0)  # (C,)
    base = (h0 + lowest)[:, None] + offsets[None, :] * up[:, 1:2] - clearance
    down = -up[:, 2:3]  # how fast pushing along the approach lowers the hand
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(down > 1e-6, base / down, np.where(base >= 0.0, np.inf, -np.inf))
    return bound


def _placements(hand: HandGeometry, config: GraspConfig) -> np.ndarray:
    """Hand-centre offsets along the closing axis that keep the sample between the fingers."""
    half = hand.opening / 2.0 - 0.004
    return np.linspace(-half, half, config.num_finger_placements)


def _bin_min(local: tuple[np.ndarray, ...], half_xs: tuple[float, ...], reach: float, nbins: int) -> np.ndarray:
    """Return (C, S, nbins + 1) nearest z per closing-axis bin for each slab |x| < half_x; +inf if empty.

    The extra last column is a +inf sentinel so band ends may equal ``nbins``.
    One dense scatter-min per slab: no index lists, points outside write +inf.
    """
    x, y, z = local
    count = x.shape[0]
    bins = np.clip(((y + reach) * (1.0 / BIN)).astype(np.int32), 0, nbins - 1)
    bins += (np.arange(count, dtype=np.int32) * (nbins + 1))[:, None]
    near_y = np.abs(y) < reach
    ax = np.abs(x)
    out = []
    for half_x in half_xs:
        values = np.where(near_y & (ax < half_x), z, np.float32(np.inf))
        # float32 like z: ufunc.at takes its fast path only when the dtypes match (20x).
        acc = np.full(count * (nbins + 1), np.inf, dtype=np.float32)
        np.minimum.at(acc, bins.ravel(), values.ravel())
        out.append(acc.reshape(count, nbins + 1))
    return np.stack(out, axis=1).astype(np.float64)


def _band_min(zmin: np.ndarray, offsets: np.ndarray, y_lo: float, y_hi: float, reach: float) -> np.ndarray:
    """Return (C, P) minimum of ``zmin`` over the band y_lo <= |y - c| < y_hi for each offset c.

    Bins partly inside a band count (conservative).  ``np.minimum.reduceat``
    over interleaved (start, end) pairs gives every window's minimum in one call.
    """
    nbins = zmin.shape[1] - 1

    def window(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        start = np.clip(np.floor((a + reach) / BIN), 0, nbins - 1).astype(np.int64)
        end = np.clip(np.ceil((b + reach) / BIN), 1, nbins).astype(np.int64)
        return start, np.maximum(end, start + 1)

    if y_lo <= 0.0:
        windows = [window(offsets - y_hi, offsets + y_hi)]
    else:
        windows = [window(offsets + y_lo, offsets + y_hi), window(offsets - y_hi, offsets - y_lo)]
    result = np.full((zmin.shape[0], len(offsets)), np.inf)
    for start, end in windows:
        idx = np.stack([start, end], axis=1).reshape(-1)
        mins = np.minimum.reduceat(zmin, idx, axis=1)[:, 0::2]
        result = np.minimum(result, mins)
    return result


def _best_placement(ok: np.ndarray, support: np.ndarray, offsets: np.ndarray, depth: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pick per candidate the valid placement of most support, the middle one among ties; return (valid, centre, depth).

    GPD keeps the middle valid placement, which centres a solid part between the
    fingers.  On a hollow or thin part every placement from straddling the near
    wall to spanning the body is valid, and the middle one straddles the wall;
    the most-support placements span the body, and their middle centres it.
    """
    best = np.where(ok, support, -1.0).max(axis=1, keepdims=True)
    top = ok & (support >= best)
    counts = top.sum(axis=1)
    rank = np.cumsum(top, axis=1)
    chosen = np.argmax(rank > (counts // 2)[:, None], axis=1)
    rows = np.arange(len(ok))
    return counts > 0, offsets[chosen], np.where(counts > 0, depth[rows, chosen], 0.0)
