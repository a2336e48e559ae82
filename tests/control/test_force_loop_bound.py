"""ForceLoopBound (docs/algorithm.md E11): the human's damping identified from the force's answer to the
handle's velocity above the handshake's band, and the gain scale κ/(k_f Ĉ τ) it gives."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_control.force_loop_bound import ForceLoopBound, force_loop_bound
from mrm_control.intention import validate_params

T = 1e-3


def _human(c: float, g: float, seconds: float, seed: int = 0, noise_n: float = 0.0):
    """A handshake (1 Hz, 30 mm) plus the robot's own motion above it (a 60 Hz ring and broadband jitter)
    on x and y; the human's force f = G(z_Hd − z) − C ż with z_Hd the handshake alone."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, T)
    z_hd = np.stack([0.0 * t, 0.03 * np.sin(2 * np.pi * t), 0.0 * t], axis=1)
    own = np.stack([2e-4 * np.sin(2 * np.pi * 60 * t), 1e-4 * np.sin(2 * np.pi * 45 * t), 0.0 * t], axis=1)
    own += np.cumsum(rng.normal(0.0, 2e-6, own.shape), axis=0)
    z = z_hd + own
    zd = np.gradient(z, T, axis=0)
    f = g * (z_hd - z) - c * zd + rng.normal(0.0, noise_n, z.shape)
    return f, zd


@pytest.mark.parametrize("c, g", [(10.0, 150.0), (20.0, 300.0), (35.0, 800.0), (50.0, 1200.0)])
def test_identifies_the_human_damping_on_every_moving_axis(c, g):
    f, zd = _human(c, g, 2.0, noise_n=0.02)
    b = ForceLoopBound(T, gain_per_damping=21.0, delay_s=2.6e-3, axes=(0, 1))
    for k in range(len(f)):
        b.update(f[k].tolist(), zd[k].tolist())
    assert b.damping[0] == pytest.approx(c, rel=0.05)   # x: the robot's own motion only
    assert b.damping[1] == pytest.approx(c, rel=0.10)   # y: the handshake is filtered out
    assert b.damping_limit == pytest.approx(1.2 / (21.0 * 2.6e-3))


def test_scale_is_kappa_over_kf_c_tau_above_the_limit_and_one_below():
    kf, tau = 21.0, 2.6e-3
    limit = 1.2 / (kf * tau)                     # ≈ 22 N·s/m
    for c in (10.0, 20.0, 35.0, 50.0):
        f, zd = _human(c, 300.0, 1.5, seed=1)
        b = ForceLoopBound(T, kf, tau, axes=(0, 1))
        for k in range(len(f)):
            s = b.update(f[k].tolist(), zd[k].tolist())
        c_hat = max(b.damping)
        assert s == pytest.approx(min(1.0, limit / c_hat), rel=1e-12)
        assert s == pytest.approx(min(1.0, 1.2 / (kf * c * tau)), rel=0.08)   # against the true C


def test_no_motion_no_bound_and_a_slow_human_pull_is_not_read_as_damping():
    """An axis without motion identifies nothing; on an axis where the human pulls the handle along a slow
    trajectory and the robot follows with a small lag (f = G·lag), the force is not −C ż: Ĉ stays small."""
    b = ForceLoopBound(T, 21.0, 2.6e-3, axes=(0, 1))
    for k in range(3000):
        t = k * T
        lag = 1e-3 * math.sin(2 * math.pi * t)           # robot 1 mm behind the hand, in phase with z
        zd = [0.0, 0.03 * 2 * math.pi * math.cos(2 * math.pi * t), 0.0]
        b.update([0.0, 300.0 * lag, 0.0], zd)
    assert b.damping[0] == 0.0 and b.scale == 1.0
    assert b.damping[1] < 1.0


def test_bad_construction_and_reset():
    with pytest.raises(ValueError, match="delay_s"):
        ForceLoopBound(T, 21.0, 0.0)
    with pytest.raises(ValueError, match="window_s"):
        ForceLoopBound(T, 21.0, 1e-3, window_s=T / 2)
    b = ForceLoopBound(T, 21.0, 2.6e-3, axes=(0,))
    f, zd = _human(50.0, 300.0, 0.5)
    for k in range(len(f)):
        b.update(f[k].tolist(), zd[k].tolist())
    assert b.scale < 1.0
    b.reset()
    assert b.scale == 1.0 and b.damping == [0.0]


def test_builder_from_estimator_params():
    p = validate_params({"pd_bandwidth_rad_s": 200.0, "pd_zero_rad_s": 200.0 / 1.5, "force_loop_delay_periods": 1.5})
    b = force_loop_bound(p, T, (0, 1))
    a = 1.0 - math.exp(-2.0 * math.pi * 100.0 * T)               # the default 100 Hz residual-rate filter
    tau = 1.5 * T + (1.0 - a) / a * T
    assert b is not None and b.damping_limit == pytest.approx(1.2 / (0.07 * 1.5 * 200.0 * tau))  # k_f = 2ζω_n α_A
    lead = dict(p, lead_zero_rad_s=80.0)
    assert force_loop_bound(lead, T, (0,)).damping_limit == pytest.approx(1.2 / (0.07 * 200.0 ** 2 / 80.0 * tau))
    assert force_loop_bound(dict(p, force_loop_delay_periods=0.0), T, (0,)) is None   # off
    assert force_loop_bound(dict(p, pd_bandwidth_rad_s=0.0), T, (0,)) is None       # no PD players (e.g. pd)
