"""Human limb (eq. 7) and the handshake intention: smoothness, seeding, variation bounds."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_sim.human import HandshakeIntention, HumanLimb

C = np.array([0.3, 0.25, 0.1])
A = np.array([0.0, 0.03, 0.01])


def hs(seed=1, **kw):
    args = dict(frequency_hz=1.0, frequency_variation=0.1, amplitude_variation=0.2, ramp_s=1.0)
    args.update(kw)
    return HandshakeIntention(C, A, rng=seed, **args)


def test_limb_force_is_eq7():
    limb = HumanLimb([20.0, 30.0, 40.0], [300.0, 400.0, 500.0], hs())
    z_hd, z, dz = np.array([0.31, 0.2, 0.1]), np.array([0.3, 0.21, 0.12]), np.array([0.1, -0.2, 0.05])
    # f = −C_H ż + G_H (z_Hd − z), by hand
    assert np.allclose(limb.force_at(z_hd, z, dz), [-2.0 + 3.0, 6.0 - 4.0, -2.0 - 10.0])
    t = 2.3
    assert np.allclose(limb.force(t, z, dz), limb.force_at(hs().at(t)[0], z, dz))


def test_starts_at_rest_at_the_centre():
    z, dz, ddz = hs().at(0.0)
    assert np.allclose(z, C) and np.allclose(dz, 0) and np.allclose(ddz, 0)
    assert np.allclose(hs().at(-1.0)[0], C)


def test_derivatives_are_consistent_and_c2_across_cycle_boundaries():
    h = hs(seed=3)
    ts = np.arange(0.0, 12.0, 1e-4)
    Z = np.array([h.at(t) for t in ts])          # (N, 3, 3): z, ż, z̈
    y, dy, ddy = Z[:, 0, 1], Z[:, 1, 1], Z[:, 2, 1]
    # central differences of z and ż give ż and z̈ everywhere (also across knots)
    assert np.max(np.abs((y[2:] - y[:-2]) / 2e-4 - dy[1:-1])) < 1e-6
    assert np.max(np.abs((dy[2:] - dy[:-2]) / 2e-4 - ddy[1:-1])) < 1e-5
    # z̈ has no jumps: its sample-to-sample change is bounded by (jerk · dt)
    jerk_bound = 2.0 * 1.2 * 0.03 * (2 * np.pi * 1.1) ** 3 * 1e-4
    assert np.max(np.abs(np.diff(ddy))) < jerk_bound
    # and at each knot left and right limits agree
    knots, _, _ = h.knots(12.0)
    for tk in knots[1:-1]:
        lo, hi = h.at(tk - 1e-9), h.at(tk + 1e-9)
        for a, b in zip(lo, hi):
            assert np.allclose(a, b, atol=1e-6)


def test_seeded_reproducibility_and_query_order_independence():
    a, b, c = hs(seed=7), hs(seed=7), hs(seed=8)
    ts = np.linspace(0, 20, 501)
    za = np.array([a.position(t) for t in ts])
    zb = np.array([b.position(t) for t in ts[::-1]])[::-1]   # queried backwards
    zc = np.array([c.position(t) for t in ts])
    assert np.array_equal(za, zb)
    assert not np.allclose(za, zc)
    assert np.allclose(hs(seed=7).positions(ts), za, atol=1e-15)


def test_variation_bounds():
    h = hs(seed=11)
    knots, f, a = h.knots(200.0)
    assert len(knots) > 150
    assert np.all((f >= 0.9) & (f <= 1.1)) and np.ptp(f) > 0.1     # ±10 %, and it does vary
    assert np.all((a >= 0.8) & (a <= 1.2)) and np.ptp(a) > 0.2     # ±20 %
    ts = np.arange(1.0, 200.0, 2e-3)
    # instantaneous frequency stays within the bounds
    w = np.array([h.scalars(t)[4] for t in ts[::10]]) / (2 * np.pi)
    assert w.min() >= 0.9 - 1e-12 and w.max() <= 1.1 + 1e-12
    # after the ramp every half-cycle's peak is within ±20 % of the amplitude
    y = h.positions(ts)[:, 1] - C[1]
    crossings = np.flatnonzero(np.diff(np.sign(y)) != 0)
    peaks = [np.max(np.abs(y[i0:i1])) for i0, i1 in zip(crossings[:-1], crossings[1:])]
    assert 0.8 * 0.03 - 1e-9 <= min(peaks) and max(peaks) <= 1.2 * 0.03 + 1e-9
    half_periods = np.diff(ts[crossings])
    assert half_periods.min() > 0.5 / 1.1 - 0.01 and half_periods.max() < 0.5 / 0.9 + 0.01


def test_ramp_in_and_static_hand():
    h = hs(seed=2, ramp_s=2.0, amplitude_variation=0.0, frequency_variation=0.0)
    y = h.positions(np.linspace(0, 0.5, 200))[:, 1] - C[1]
    assert np.max(np.abs(y)) < 0.03 * 0.2          # still ramping (σ(0.25) ≈ 0.1)
    still = HandshakeIntention(C, A, frequency_hz=0.0)
    assert np.allclose(still.at(5.0)[0], C) and np.allclose(still.at(5.0)[1], 0)


def test_bad_parameters():
    with pytest.raises(ValueError):
        HandshakeIntention(C, [0, np.nan, 0])
    with pytest.raises(ValueError):
        HandshakeIntention(C, A, frequency_variation=1.5)
    with pytest.raises(ValueError):
        HumanLimb([-1, 0, 0], [0, 0, 0], hs())
