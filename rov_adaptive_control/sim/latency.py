"""Latency statistics in constant memory, for a node that runs for hours.

A fixed-bin histogram: every latency falls in a bin of width bin_s (the last bin takes
everything from max_s up), so a quantile is known to within one bin whatever the run's
length, and the memory is the bins' counts only (and the few worst latencies, each with
the tag its caller gave it: when it happened, to tell a stall's cause afterwards).
"""
import heapq
import math

import numpy as np


class LatencyHistogram:
    """Latencies in s; quantiles as the upper edge of their bin (never below the true value).

    bin_s : bin width, s; max_s : the upper end of the binned range, s (later values go to
    the overflow bin, whose quantiles are the largest latency seen); worst_kept : how many of
    the largest latencies `worst()` keeps with their tags.
    """

    def __init__(self, bin_s: float = 1e-5, max_s: float = 0.1, worst_kept: int = 5):
        if not (bin_s > 0.0 and max_s > bin_s and math.isfinite(max_s)):
            raise ValueError(f"need 0 < bin_s < max_s < inf, got bin_s = {bin_s!r}, "
                             f"max_s = {max_s!r}")
        self.bin_s = bin_s
        self.n_bins = int(math.ceil(max_s / bin_s))
        self.counts = np.zeros(self.n_bins + 1, dtype=np.int64)
        self.count = 0
        self.max_s = 0.0
        self.worst_kept = worst_kept
        self._worst = []                # min-heap of (latency_s, order, tag), worst_kept long

    def add(self, latency_s: float, tag=None) -> None:
        """One latency, s (a negative one, clock granularity, counts as 0); tag : anything
        that says when it happened (kept for the worst_kept largest)."""
        latency_s = max(float(latency_s), 0.0)
        self.counts[min(int(latency_s / self.bin_s), self.n_bins)] += 1
        self.count += 1
        self.max_s = max(self.max_s, latency_s)
        worst = self._worst
        if len(worst) < self.worst_kept:
            heapq.heappush(worst, (latency_s, self.count, tag))
        elif latency_s > worst[0][0]:
            heapq.heapreplace(worst, (latency_s, self.count, tag))

    def worst(self) -> list:
        """[(latency_s, tag)] of the worst_kept largest latencies, largest first (of equal
        ones, the earliest)."""
        return [(latency, tag) for latency, _, tag in
                sorted(self._worst, key=lambda e: (-e[0], e[1]))]

    def quantile(self, q: float) -> float:
        """The q-quantile (0 < q <= 1), s: the upper edge of the bin holding the smallest
        latency x with a fraction >= q of the latencies at or below x; NaN with no data."""
        if not 0.0 < q <= 1.0:
            raise ValueError(f"q must be in (0, 1], got {q!r}")
        if self.count == 0:
            return math.nan
        rank = max(1, math.ceil(q * self.count - 1e-9))
        index = int(np.searchsorted(np.cumsum(self.counts), rank))
        if index >= self.n_bins:
            return self.max_s
        return min((index + 1) * self.bin_s, self.max_s)


def worst_text(worst) -> str:
    """LatencyHistogram.worst() of latencies tagged (n, sent_ns) as "ms@n@sent_ns" entries
    joined by ", " (n: the sample; sent_ns: when it started, system clock, ns): when each
    happened, to be set beside the machine's own counters of that moment (dds_bench)."""
    return ", ".join(f"{latency_s * 1e3:.3f}@{n}@{sent_ns}" for latency_s, (n, sent_ns) in worst)


def parse_worst(text: str) -> list:
    """worst_text's entries back as [(latency_ms, n, sent_ns)]; ValueError for other text."""
    out = []
    for entry in filter(None, (e.strip() for e in text.split(","))):
        ms, n, sent_ns = entry.split("@")
        out.append((float(ms), int(n), int(sent_ns)))
    return out
