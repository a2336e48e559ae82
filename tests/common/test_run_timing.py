"""mrm_common.run_timing: the latency figures of /diagnostics against numpy's percentiles (the oracle)."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.run_timing import LatencyStats, sorted_percentile


@pytest.mark.parametrize("n", [1, 2, 3, 10, 999, 1000])
def test_sorted_percentile_is_numpys_linear_percentile(n):
    rng = np.random.default_rng(n)
    values = sorted(rng.exponential(300.0, n).tolist())
    for q in (0, 1, 50, 99, 99.9, 100):
        assert sorted_percentile(values, q) == pytest.approx(float(np.percentile(values, q)), rel=1e-12, abs=1e-12)


def test_latency_window_values_and_reset():
    lat = LatencyStats(1)
    dts = np.random.default_rng(3).uniform(100.0, 900.0, 500)
    for k, dt in enumerate(dts):
        lat.published(k, 0)
        lat.command(k, 1, int(round(dt * 1000)))
    got = lat.values()
    w = [round(dt * 1000) * 1e-3 for dt in dts]
    assert got["latency_cycles"] == "500"
    assert got["latency_p50_us"] == f"{np.percentile(w, 50):.1f}" and got["latency_p99_us"] == f"{np.percentile(w, 99):.1f}"
    assert got["latency_max_us"] == f"{max(w):.1f}"
    assert lat.values() == {"latency_cycles": "0"}  # the window starts again
    assert len(lat.samples_us) == 500  # the run's summary keeps them all
