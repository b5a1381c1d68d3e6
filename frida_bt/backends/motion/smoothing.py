"""Path smoothing within a time budget, and validation of the result.

RRTConnect paths zig-zag; OMPL's ``simplifySolution()`` without a duration
runs until it converges (~200 ms measured) and, with a short one, returned
paths that failed ``check()`` one time in fifteen.  So smoothing here is our
own shortcutter with a hard wall-clock budget, drawing from the injected
generator, whose every spliced segment goes through the same edge check as
planning.  The caller still validates the result (OMPL ``path.check()`` and a
dense re-check) and falls back to the raw path if it fails.

Two passes:

1. Greedy vertex reduction: from each kept waypoint, jump to the farthest
   later waypoint reachable by a free straight segment.
2. Random shortcuts: pick two points anywhere on the path (mid-segment too),
   and splice the straight segment between them if it is free.  Fewer and
   straighter segments also matter for timing: ruckig stops at each waypoint.
"""

from __future__ import annotations

import time

import numpy as np

from frida_bt.backends.motion.collision import CollisionChecker


def path_length(path: np.ndarray) -> float:
    """Total joint-space length of ``path`` (M, 6), rad (L2 per segment)."""
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


def reduce_vertices(path: np.ndarray, checker: CollisionChecker, resolution: float,
                    deadline: float) -> np.ndarray:
    """Drop waypoints the path can skip with a free straight segment (greedy, farthest first)."""
    kept = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and (time.perf_counter() > deadline or not checker.motion_valid(path[i], path[j], resolution)):
            j -= 1
        kept.append(path[j])
        i = j
    return np.array(kept)


def shortcut(path: np.ndarray, checker: CollisionChecker, *, rng: np.random.Generator, resolution: float,
             budget: float = 0.01, max_tries: int = 60) -> np.ndarray:
    """Shorten ``path`` within ``budget`` seconds; every accepted segment is collision-checked.

    Args:
        path: (M, 6) valid path, rad.
        checker: configured collision checker.
        rng: picks the shortcut points.
        resolution: edge-check resolution, rad.
        budget: wall-clock limit, seconds.
        max_tries: random shortcut attempts at most.

    Returns:
        A path with the same ends, no longer than the input.
    """
    deadline = time.perf_counter() + budget
    out = reduce_vertices(np.asarray(path, dtype=float), checker, resolution, deadline)
    for _ in range(max_tries):
        if len(out) < 3 or time.perf_counter() > deadline:
            break
        seg = np.linalg.norm(np.diff(out, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        a, b = np.sort(rng.uniform(0.0, cum[-1], size=2))
        ia, ib = np.searchsorted(cum, a, side="right") - 1, np.searchsorted(cum, b, side="right") - 1
        if ia == ib:
            continue  # both on one segment: nothing to gain
        qa = out[ia] + (a - cum[ia]) / max(seg[ia], 1e-12) * (out[ia + 1] - out[ia])
        qb = out[ib] + (b - cum[ib]) / max(seg[ib], 1e-12) * (out[ib + 1] - out[ib])
        if checker.motion_valid(qa, qb, resolution):
            out = np.vstack([out[: ia + 1], qa, qb, out[ib + 1:]])
            out = _drop_duplicates(out)
    return out


def _drop_duplicates(path: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(path, axis=0), axis=1) > tol
    return path[keep]
