"""Metrics against hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_tools.metrics import compute_metrics, weight_drift_percent, windowed_rms_mrad
from mrm_tools.series import RunSeries


def _series(K=2001, n=2, settle=0.0) -> RunSeries:
    t = np.linspace(0.0, 2.0, K)
    q = np.zeros((K, n))
    q_hat = np.zeros((K, n))
    q[:, 0] = 1e-3 * np.sin(2 * np.pi * 5 * t)       # RMS 1/√2 mrad, peak 1 mrad
    effort = np.zeros((K, n))
    effort[:, 1] = np.sin(2 * np.pi * 1 * t)          # total variation 4 per period of 1 s
    force = np.zeros((K, 3))
    force[:, 1] = np.where(t < 1.0, 0.05, 0.3)        # half the time ≤ 0.1 N
    return RunSeries("x", t, q, np.zeros((K, n)), q_hat, effort, effort.copy(), force, np.array([100.0, 100.0]),
                     settle_s=settle)


def test_tracking_force_and_chattering_match_hand_values():
    m = compute_metrics(_series())
    assert m["track_rms_mrad"][0] == pytest.approx(1 / np.sqrt(2), rel=1e-3)
    assert m["track_peak_mrad"][0] == pytest.approx(1.0, rel=1e-4)
    assert m["track_rms_mrad"][1] == 0.0
    assert m["force_peak_n"] == pytest.approx(0.3)
    assert m["force_comfort_fraction"] == pytest.approx(0.5, abs=1e-3)
    assert m["force_rms_n"] == pytest.approx(np.sqrt((0.05**2 + 0.3**2) / 2), rel=1e-3)
    assert m["chattering_nm_per_s"][1] == pytest.approx(4.0, rel=1e-3)   # TV 8 over 2 s
    assert m["motor_torque_peak_nm"][1] == pytest.approx(0.01, rel=1e-3)  # effort / γ


def test_settle_window_excludes_start():
    s = _series(settle=1.0)
    m = compute_metrics(s)
    assert m["force_comfort_fraction"] == pytest.approx(0.0, abs=1e-3)
    assert windowed_rms_mrad(s, 0.5)[0] == pytest.approx(0.5, rel=2e-2)   # pooled over 2 joints


def test_weight_drift():
    w = np.ones((8, 3))
    w[-1] = [1.0, 1.0, 1.1]
    assert weight_drift_percent(w) == pytest.approx(100 * 0.1 / np.sqrt(3))


def test_run_with_missing_samples_gets_its_figures_over_the_valid_part():
    """A run that stopped in a safe state (its last second lost: NaN) gets the figures of the valid part,
    identical to those of the run cut there, and says how much was valid."""
    full = _series()
    K = len(full.t)
    cut = K // 2 + 1  # t <= 1.0 s
    s = _series()
    for name in ("q", "q_hat", "effort", "tau_s", "force"):
        getattr(s, name)[cut:] = np.nan
    m = compute_metrics(s)
    ref = compute_metrics(RunSeries("x", full.t[:cut], full.q[:cut], full.dq[:cut], full.q_hat[:cut],
                                    full.effort[:cut], full.tau_s[:cut], full.force[:cut], full.gear_ratio))
    for key in ("track_rms_mrad", "track_peak_mrad", "motor_torque_peak_nm", "tau_s_peak_nm", "chattering_nm_per_s"):
        assert np.all(np.isfinite(m[key])), key
        np.testing.assert_allclose(m[key], ref[key], rtol=1e-12, err_msg=key)
    assert m["force_rms_n"] == pytest.approx(ref["force_rms_n"])
    assert m["force_comfort_fraction"] == pytest.approx(ref["force_comfort_fraction"]) == pytest.approx(1.0, abs=2e-3)
    assert m["valid_fraction"]["tracking"] == pytest.approx(cut / K)
    assert compute_metrics(full)["valid_fraction"] == {k: 1.0 for k in m["valid_fraction"]}
    assert not m["finite"]  # the series itself is still reported as not finite


def test_a_run_without_valid_samples_gives_nan_not_an_error():
    s = _series(K=11)
    for name in ("q", "effort", "force"):
        getattr(s, name)[:] = np.nan
    m = compute_metrics(s)
    assert np.all(np.isnan(m["track_rms_mrad"])) and np.isnan(m["force_rms_n"])
    assert m["valid_fraction"]["force"] == 0.0
    empty = compute_metrics(_series(K=11, settle=5.0))  # the window is empty (settle beyond the run)
    assert np.isnan(empty["force_peak_n"]) and np.all(np.isnan(empty["chattering_nm_per_s"]))
