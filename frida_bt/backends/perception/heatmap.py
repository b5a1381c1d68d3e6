"""Heatmap placement (FRIDA's heatmapPlace_Server), vectorised, with its defects fixed.

FRIDA bins the table cloud on a 15 mm grid, heats the surface with a
Gaussian 0.30 m wide, cools empty cells with one 0.15 m wide ×10, keeps
heat − cool on the surface, weights it for prefer_closest / close_point /
close_by, and takes the argmax.  Fixed here, each with a test in
tests/perception/test_heatmap.py:

* close_by sides: FRIDA's weight ``1 − (d/0.3)(1 + cos θ)`` favours the side
  *opposite* the request; ours keeps only cells within ``side_cone`` of the
  requested direction.
* left/right: FRIDA maps left to −y; under REP-103 left is +y of base_link.
* close_to: FRIDA's manager re-creates the request and drops it; a request
  with ``close_to`` but no ``close_point`` fails here instead of silently
  placing anywhere.
* the special_request key: the manager writes ``location``, the server reads
  ``position``; :func:`parse_special_request` accepts both.

Beyond FRIDA: a hard clearance mask (object radius + clearance from every
obstacle, the object radius from the surface's edge), so the score can never
pick a cell beside a bottle; a hand mask, so no obstacle as tall as the
placing hand's lowest point stands under the hand (a can held from the side
has the gripper and wrist 4-18 cm behind it, and in 7 of 200 place runs they
came down on a neighbour the object's own clearance had kept clear of the
can); and ranked, mutually separated candidates for try-each.
"""

from __future__ import annotations

import json
import math

import numpy as np

from frida_bt.backends.jobs import ComputeJob
from frida_bt.backends.perception import snap
from frida_bt.backends.perception.cloud import heights, plane_z
from frida_bt.backends.perception.config import HeatmapConfig
from frida_bt.errors import BackendError
from frida_bt.types import Code, FailureKind, PlaceRequest, PlaneCloud, Point

SIDES = ("", "close", "front", "back", "left", "right", "top")


def parse_special_request(text: str) -> tuple[str, str]:
    """Parse FRIDA's special_request JSON into (object label, side).

    Accepts the documented key ``position`` and the manager's ``location``.

    Raises:
        BackendError: MISSING_INPUT for malformed JSON, an unknown request or side, or
            conflicting ``position`` and ``location``.
    """
    if not text.strip():
        return "", ""
    try:
        req = json.loads(text)
    except json.JSONDecodeError as e:
        raise BackendError(FailureKind.PERCEPTION, Code.MISSING_INPUT, f"special_request is not JSON: {e}") from e
    if not isinstance(req, dict) or req.get("request", "close_by") != "close_by":
        raise BackendError(FailureKind.PERCEPTION, Code.MISSING_INPUT,
                           f"special_request must be {{'request': 'close_by', ...}}, got {text!r}")
    sides = {req[k] for k in ("position", "location") if k in req}
    if len(sides) > 1:
        raise BackendError(FailureKind.PERCEPTION, Code.MISSING_INPUT,
                           f"special_request has position and location disagreeing: {sorted(sides)}")
    side = sides.pop() if sides else "close"
    if side not in SIDES:
        raise BackendError(FailureKind.PERCEPTION, Code.MISSING_INPUT,
                           f"unknown side {side!r}; known: {', '.join(s for s in SIDES if s)}")
    return str(req.get("object", "")), side


def side_direction(side: str, forward_yaw: float) -> np.ndarray:
    """Unit xy direction of a close_by side in the cloud frame; REP-103: front +x, left +y of base_link."""
    yaw = forward_yaw + {"front": 0.0, "left": math.pi / 2, "back": math.pi, "right": -math.pi / 2}[side]
    return np.array([math.cos(yaw), math.sin(yaw)])


def _kernel(length: float, grid: float) -> np.ndarray:
    """FRIDA's Gaussian: 2n+1 cells spanning ``length`` with sigma n cells (0.30 m: 21 cells, sigma 10)."""
    n = int(round(length / grid / 2.0))
    ax = np.arange(-n, n + 1)
    g = np.exp(-0.5 * (ax / max(n, 1)) ** 2)
    k = np.outer(g, g)
    return k / k.sum()


def _convolve(a: np.ndarray, k: np.ndarray) -> np.ndarray:
    """'same'-size 2-D convolution by FFT (zero outside the grid)."""
    shape = (a.shape[0] + k.shape[0] - 1, a.shape[1] + k.shape[1] - 1)
    full = np.fft.irfft2(np.fft.rfft2(a, shape) * np.fft.rfft2(k, shape), shape)
    r0, c0 = k.shape[0] // 2, k.shape[1] // 2
    return full[r0:r0 + a.shape[0], c0:c0 + a.shape[1]]


def _dilate(mask: np.ndarray, radius_cells: float) -> np.ndarray:
    """Cells within ``radius_cells`` of any set cell (disc structuring element)."""
    n = int(math.ceil(radius_cells))
    ax = np.arange(-n, n + 1)
    disc = (ax[:, None] ** 2 + ax[None, :] ** 2 <= radius_cells ** 2).astype(float)
    return _convolve(mask.astype(float), disc) > 0.5


class Grid:
    """A 2-D xy grid of ``cell`` metres, padded by ``pad`` cells around the given points."""

    def __init__(self, xy: np.ndarray, cell: float, pad: int) -> None:
        self.cell = cell
        self.origin = xy.min(axis=0) - pad * cell
        self.shape = tuple(int(v) for v in np.ceil((xy.max(axis=0) + pad * cell - self.origin) / cell) + 1)
        ii, jj = np.indices(self.shape)
        self.centres = np.stack([self.origin[0] + (ii + 0.5) * cell, self.origin[1] + (jj + 0.5) * cell], axis=-1)

    def occupancy(self, xy: np.ndarray) -> np.ndarray:
        """Boolean grid of cells containing at least one point."""
        out = np.zeros(self.shape, dtype=bool)
        if xy is not None and len(xy):
            idx = np.floor((xy - self.origin) / self.cell).astype(np.int64)
            ok = (idx >= 0).all(axis=1) & (idx[:, 0] < self.shape[0]) & (idx[:, 1] < self.shape[1])
            out[idx[ok, 0], idx[ok, 1]] = True
        return out


def _reference_weight(grid: Grid, ref: np.ndarray, side: str, config: HeatmapConfig) -> np.ndarray:
    """close_point / close_by weight: linear falloff from the reference, within the side's cone."""
    offset = grid.centres - ref
    d = np.linalg.norm(offset, axis=-1)
    # Past the falloff a faint tail keeps the nearest free cell preferred over failing.
    w = np.maximum(0.0, 1.0 - d / config.falloff) + 1e-3 * np.exp(-d / config.falloff)
    if side in ("front", "back", "left", "right"):
        cos_t = (offset @ side_direction(side, config.forward_yaw)) / np.maximum(d, 1e-9)
        cos_cone = math.cos(config.side_cone)
        w *= np.clip((cos_t - cos_cone) / (1.0 - cos_cone), 0.0, None)
    return w


def score_map(plane: PlaneCloud, request: PlaceRequest, config: HeatmapConfig) -> tuple[Grid, np.ndarray]:
    """FRIDA's heat − cool score times the request's weights, zero where placing is not allowed."""
    base = np.asarray(config.base_xy)
    xy = plane.points[:, :2]
    dist = np.linalg.norm(xy - base, axis=1)
    xy = xy[(dist <= config.max_distance) & (dist >= config.min_distance)]
    if len(xy) == 0:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_PLACE_POINT,
                           f"no surface between {config.min_distance} and {config.max_distance} m of the arm")
    cool_k = _kernel(config.cool_length, config.grid)
    grid = Grid(xy, config.grid, cool_k.shape[0])
    obstacles = grid.occupancy(None if plane.obstacles is None else plane.obstacles[:, :2])
    surface = grid.occupancy(xy)
    if config.fill_holes:
        surface = ~_dilate(~_dilate(surface, config.fill_holes), config.fill_holes)
    surface &= ~obstacles
    empty = ~surface
    heat = _convolve(surface.astype(float), _kernel(config.heat_length, config.grid))
    cool = config.cool_multiplier * _convolve(empty.astype(float), cool_k)
    score = np.clip(np.where(surface, heat - cool, 0.0), 0.0, None) + 1e-6
    r = request.object_radius / config.grid
    margin = 0.75  # cells: a point may lie anywhere in its cell, up to ~0.71 cell from the centre
    hard = obstacles if plane.obstacles is not None else empty
    allowed = surface & ~_dilate(hard, r + request.clearance / config.grid + margin) & ~_dilate(empty, r + margin)
    allowed &= ~_under_hand(grid, plane, request, config)
    d_base = np.linalg.norm(grid.centres - base, axis=-1)
    if request.prefer_closest:
        on = d_base[allowed]
        if len(on):
            score *= np.clip((on.max() - d_base) / max(on.max() - on.min(), 1e-9), 0.0, 1.0) ** 3 + 1e-6
    if request.close_point is not None:
        score *= _reference_weight(grid, np.asarray(request.close_point.xyz[:2]), request.side, config)
    score[~allowed | (d_base > config.max_distance) | (d_base < config.min_distance)] = 0.0
    return grid, score


def _under_hand(grid: Grid, plane: PlaneCloud, request: PlaceRequest, config: HeatmapConfig) -> np.ndarray:
    """Cells where the hand, setting the object down there, would meet an obstacle.

    An obstacle point counts when it stands at least as high as the hand's lowest
    point; the hand's points, projected on the grid and dilated by ``hand_margin``,
    make a kernel that the tall obstacles are correlated with.
    """
    blocked = np.zeros(grid.shape, dtype=bool)
    if not request.hand or plane.obstacles is None or not len(plane.obstacles):
        return blocked
    hand = np.asarray(request.hand, dtype=float)
    tall = plane.obstacles[heights(plane.obstacles, plane.plane) >= hand[:, 2].min()]
    if not len(tall):
        return blocked
    n = int(math.ceil((np.abs(hand[:, :2]).max() + config.hand_margin) / config.grid)) + 1
    footprint = np.zeros((2 * n + 1, 2 * n + 1), dtype=bool)
    cells = np.round(hand[:, :2] / config.grid).astype(np.int64) + n
    footprint[cells[:, 0], cells[:, 1]] = True
    footprint = _dilate(footprint, config.hand_margin / config.grid + 0.75)
    # cell c is blocked when an obstacle lies at c + offset for an offset in the footprint:
    # a correlation, so the kernel is flipped for the convolution
    return _convolve(grid.occupancy(tall[:, :2]).astype(float), footprint[::-1, ::-1].astype(float)) > 0.5


def rank(grid: Grid, score: np.ndarray, count: int, separation: float) -> list[np.ndarray]:
    """Best cells first, each at least ``separation`` from those before it (greedy suppression)."""
    flat = score.ravel()
    order = np.argsort(-flat, kind="stable")
    order = order[flat[order] > 0]
    centres = grid.centres.reshape(-1, 2)[order]
    picked: list[np.ndarray] = []
    alive = np.ones(len(order), dtype=bool)
    while len(picked) < count and alive.any():
        i = int(np.argmax(alive))
        picked.append(centres[i])
        alive &= np.linalg.norm(centres - centres[i], axis=1) >= separation
    return picked


def place_points(plane: PlaneCloud, request: PlaceRequest, config: HeatmapConfig, count: int) -> tuple[Point, ...]:
    """Ranked place points on ``plane`` for ``request``, best first, z on the surface.

    Raises:
        BackendError: MISSING_INPUT when close_to names an object whose point was not given,
            NO_PLACE_POINT when no cell is free.
    """
    if request.close_to and request.close_point is None:
        raise BackendError(FailureKind.PERCEPTION, Code.MISSING_INPUT,
                           f"close_to '{request.close_to}' has no close_point: detect it first and pass its point")
    if request.side and request.close_point is None:
        raise BackendError(FailureKind.PERCEPTION, Code.MISSING_INPUT,
                           f"close_by side '{request.side}' has no close_point: detect the reference object first")
    if request.side not in SIDES:
        raise BackendError(FailureKind.PERCEPTION, Code.MISSING_INPUT,
                           f"unknown side {request.side!r}; known: {', '.join(s for s in SIDES if s)}")
    frame = request.close_point.frame if request.close_point is not None else "link_base"
    if request.side == "top" and request.close_point is not None:
        return (request.close_point,)
    grid, score = score_map(plane, request, config)
    cells = rank(grid, score, max(1, count), config.min_separation)
    if not cells:
        raise BackendError(FailureKind.PERCEPTION, Code.NO_PLACE_POINT,
                           f"no free cell for an object of radius {request.object_radius:.3f} m "
                           f"with {request.clearance:.3f} m clearance")
    return tuple(Point((float(x), float(y), float(plane_z(plane.plane, x, y))), frame) for x, y in cells)


class HeatmapPlacing:
    """The ``Placing`` backend: heatmap place points and snap-to-plane, as ComputeJobs."""

    def __init__(self, config: HeatmapConfig | None = None) -> None:
        """Keep the heatmap settings (FRIDA's defaults unless given)."""
        self.config = config if config is not None else HeatmapConfig()

    def place_points(self, plane: PlaneCloud, request: PlaceRequest,
                     max_candidates: int) -> ComputeJob[tuple[Point, ...]]:
        """Return ranked place points on ``plane``, best first.  Fails with NO_PLACE_POINT."""
        return ComputeJob("heatmap_place", lambda: place_points(plane, request, self.config, max_candidates))

    def snap_to_plane(self, point: Point, plane: PlaneCloud) -> ComputeJob[Point]:
        """Move ``point`` onto the plane (z from the surface under it)."""
        return ComputeJob("snap_to_plane", lambda: snap.snap_to_plane(point, plane))
