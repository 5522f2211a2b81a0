"""LatencyHistogram against numpy's exact quantiles: within one bin, never below."""
import math

import numpy as np
import pytest

from rov_adaptive_control.sim.latency import LatencyHistogram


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
