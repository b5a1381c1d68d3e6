"""Path smoothing within a budget of collision checks, and validation of the result.

RRTConnect paths zig-zag; OMPL's ``simplifySolution()`` without a duration
runs until it converges (~200 ms measured) and, with a short one, returned
paths that failed ``check()`` one time in fifteen.  So smoothing here is our
own shortcutter with a budget of collision checks (deterministic, unlike a
wall-clock budget), drawing from the injected generator, whose every spliced
segment goes through the same edge check as planning (at the search's stride).
The caller still validates the result at every state (OMPL ``path.check()``)
and falls back if it fails.

Two passes:

1. Greedy vertex reduction: from each kept waypoint, jump to the farthest
   later waypoint reachable by a free straight segment.
2. Random shortcuts: pick two points anywhere on the path (mid-segment too),
   and splice the straight segment between them if it is free.  Fewer and
   straighter segments also matter for timing: ruckig stops at each waypoint.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from frida_bt.backends.motion.collision import CollisionChecker


def path_length(path: np.ndarray) -> float:
    """Total joint-space length of ``path`` (M, 6), rad (L2 per segment)."""
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


def reduce_vertices(path: np.ndarray, free: Callable[[np.ndarray, np.ndarray], bool],
                    out_of_budget: Callable[[], bool]) -> np.ndarray:
    """Drop waypoints the path can skip with a free straight segment (greedy, farthest first)."""
    kept = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and (out_of_budget() or not free(path[i], path[j])):
            j -= 1
        kept.append(path[j])
        i = j
    return np.array(kept)


def shortcut(path: np.ndarray, checker: CollisionChecker, *, rng: np.random.Generator, resolution: float,
             check_budget: int = 400, max_tries: int = 60, stride: int = 1) -> np.ndarray:
    """Shorten ``path`` within a budget of collision checks; every accepted segment is checked.

    The budget counts states checked, not seconds, so that the same seed gives the same path
    on any machine.  No clock cuts it short, not even as a safety net: a wall-clock cap fired
    on a loaded machine (the plan bench's path length p50 moved from 3.61 to 3.59 rad at load
    20), so paths, and the sim traces that follow them, depended on the load.  The budget bounds
    the work: once it is spent no segment is checked, and at most ``max_tries`` shortcuts run.

    Args:
        path: (M, 6) valid path, rad.
        checker: configured collision checker.
        rng: picks the shortcut points.
        resolution: edge-check resolution, rad.
        check_budget: states the smoothing may check.
        max_tries: random shortcut attempts at most.
        stride: check every ``stride``-th state of a segment (and its last), as the search did;
            the caller then checks the result at every state.  The budget still counts every
            state of a segment: as many tries as at stride 1, each cheaper.

    Returns:
        A path with the same ends, no longer than the input.
    """
    spent = [0]

    def out_of_budget() -> bool:
        return spent[0] >= check_budget

    def free(qa: np.ndarray, qb: np.ndarray) -> bool:
        # Charge the segment's full state count whatever the checker does (early exit,
        # remembered edges), so the same seed spends the budget the same way.
        spent[0] += int(np.ceil(np.linalg.norm(qb - qa) / resolution))
        return checker.motion_valid(qa, qb, resolution, stride)

    out = reduce_vertices(np.asarray(path, dtype=float), free, out_of_budget)
    seg = cum = None  # the path's segment and arc lengths, kept until a shortcut changes the path
    for _ in range(max_tries):
        if len(out) < 3 or out_of_budget():
            break
        if cum is None:
            seg = np.linalg.norm(np.diff(out, axis=0), axis=1)
            cum = np.concatenate([[0.0], np.cumsum(seg)])
        a, b = np.sort(rng.uniform(0.0, cum[-1], size=2))
        ia, ib = np.searchsorted(cum, a, side="right") - 1, np.searchsorted(cum, b, side="right") - 1
        if ia == ib:
            continue  # both on one segment: nothing to gain
        qa = out[ia] + (a - cum[ia]) / max(seg[ia], 1e-12) * (out[ia + 1] - out[ia])
        qb = out[ib] + (b - cum[ib]) / max(seg[ib], 1e-12) * (out[ib + 1] - out[ib])
        if free(qa, qb):
            out = _drop_duplicates(np.vstack([out[: ia + 1], qa, qb, out[ib + 1:]]))
            cum = None
    return out


def _drop_duplicates(path: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(path, axis=0), axis=1) > tol
    return path[keep]
