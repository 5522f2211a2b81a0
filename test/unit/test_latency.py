"""LatencyHistogram against numpy's exact quantiles: within one bin, never below."""
import math

import numpy as np
import pytest

from rov_adaptive_control.sim.latency import LatencyHistogram, parse_worst, worst_text


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_quantiles_are_the_exact_ones_rounded_up_to_their_bin(seed):
    rng = np.random.default_rng(seed)
    latencies = np.concatenate([rng.gamma(2.0, 0.6e-3, 5000), rng.uniform(0, 0.02, 50)])
    hist = LatencyHistogram(bin_s=1e-5, max_s=0.1)
    for x in latencies:
        hist.add(x)
    assert hist.count == latencies.size and hist.max_s == latencies.max()
    for q in (0.01, 0.5, 0.9, 0.99, 0.999, 1.0):
        exact = np.percentile(latencies, 100 * q, method="inverted_cdf")
        got = hist.quantile(q)
        assert exact <= got <= exact + 1e-5 + 1e-15, q


def test_overflow_bin_reports_the_largest_latency_seen():
    hist = LatencyHistogram(bin_s=1e-3, max_s=0.01)
    for x in [0.0005] * 98 + [0.5, 0.7]:
        hist.add(x)
    assert hist.quantile(0.5) == pytest.approx(1e-3)
    assert hist.quantile(0.99) == 0.7 and hist.quantile(1.0) == 0.7
    hist.add(-1e-6)                       # clock granularity: counted as zero
    assert hist.counts[0] == 99 and hist.count == 101


def test_empty_and_invalid_arguments():
    assert math.isnan(LatencyHistogram().quantile(0.99))
    with pytest.raises(ValueError, match="q must be"):
        LatencyHistogram().quantile(0.0)
    with pytest.raises(ValueError, match="bin_s"):
        LatencyHistogram(bin_s=0.1, max_s=0.01)


def test_worst_keeps_the_largest_latencies_with_their_tags_largest_first():
    hist = LatencyHistogram(worst_kept=3)
    latencies = [0.001, 0.033, 0.002, 0.5, 0.004, 0.033, 0.0001]
    for i, x in enumerate(latencies):
        hist.add(x, tag=i)
    assert hist.worst() == [(0.5, 3), (0.033, 1), (0.033, 5)]
    assert LatencyHistogram().worst() == []
    untagged = LatencyHistogram(worst_kept=1)
    untagged.add(-1.0)
    assert untagged.worst() == [(0.0, None)]


def test_worst_text_reads_back():
    hist = LatencyHistogram(worst_kept=2)
    for n, x in enumerate([0.0012, 0.0331, 0.0009]):
        hist.add(x, tag=(n, 1_765_000_000_000_000_000 + n))
    text = worst_text(hist.worst())
    assert text == "33.100@1@1765000000000000001, 1.200@0@1765000000000000000"
    assert parse_worst(text) == [(33.1, 1, 1765000000000000001), (1.2, 0, 1765000000000000000)]
    assert parse_worst("") == [] and worst_text([]) == ""
    with pytest.raises(ValueError):
        parse_worst("33.1@1")
