"""A latency distribution as a compact histogram for a bench's JSON line (``latency`` key).

Component benches keep their p50/p95 figures and add, per measured series, the
histogram ``--plot`` draws: log-spaced bins (``BINS_PER_DECADE`` a decade, edges
rounded to 4 significant digits), so a JSON line stays short whatever N is and the
plot's data is exactly what the line holds.
"""

from __future__ import annotations

import math
from typing import Any

BINS_PER_DECADE = 10
"""Bin width on the log axis: 10 a decade is about 26% per bin, finer than a p50/p95 pair says."""


def histogram(values: list[float], unit: str = "ms") -> dict[str, Any]:
    """Return ``{"unit", "n", "edges", "counts"}``: counts of ``values`` in log-spaced bins.

    ``edges`` has one more entry than ``counts``; a value equal to an edge falls in the bin
    it opens.  Values <= 0 (a timer that read nothing) are put in the first bin.
    """
    if not values:
        return {"unit": unit, "n": 0, "edges": [], "counts": []}
    positive = [v for v in values if v > 0] or [1e-9]
    lo = math.floor(math.log10(min(positive)) * BINS_PER_DECADE)
    hi = math.floor(math.log10(max(positive)) * BINS_PER_DECADE) + 1
    edges = [float(f"{10 ** (k / BINS_PER_DECADE):.4g}") for k in range(lo, hi + 1)]
    counts = [0] * (len(edges) - 1)
    for v in values:
        k = math.floor(math.log10(v) * BINS_PER_DECADE) - lo if v > 0 else 0
        counts[min(max(k, 0), len(counts) - 1)] += 1
    return {"unit": unit, "n": len(values), "edges": edges, "counts": counts}
