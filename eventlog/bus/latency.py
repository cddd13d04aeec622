"""A latency histogram of fixed size: log-spaced bins from a microsecond to 1000 s, percentiles read off them."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

EDGES_NS = np.geomspace(1e3, 1e12, 541)
"""Bin edges: each bin is 3.9 % wider than the one before, so a percentile is within 4 % of the truth."""


class LatencyHistogram:
    """Counts of durations (ns) per bin; memory stays the same however many are added."""

    def __init__(self) -> None:
        self.counts = np.zeros(len(EDGES_NS) + 1, dtype=np.int64)
        self.count = 0
        self.max_ns = 0

    def add(self, durations_ns: Sequence[int]) -> None:
        if not len(durations_ns):
            return
        values = np.asarray(durations_ns, dtype=np.int64)
        self.counts += np.bincount(np.searchsorted(EDGES_NS, values), minlength=len(self.counts))
        self.count += len(values)
        self.max_ns = max(self.max_ns, int(values.max()))

    def percentile_ns(self, q: float) -> float:
        """The upper edge of the bin holding the ``q``-th percentile (0 when empty)."""
        if not self.count:
            return 0.0
        rank = max(1, int(np.ceil(q / 100 * self.count)))
        index = int(np.searchsorted(np.cumsum(self.counts), rank))
        return float(min(EDGES_NS[min(index, len(EDGES_NS) - 1)], self.max_ns))

    def summary_ms(self) -> dict[str, float]:
        """Count, p50, p90, p99, p99.9 and max, in milliseconds."""
        return {"count": self.count, **{f"p{q:g}": round(self.percentile_ns(q) / 1e6, 3) for q in (50, 90, 99, 99.9)},
                "max": round(self.max_ns / 1e6, 3)}
