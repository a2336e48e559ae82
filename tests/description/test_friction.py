"""Friction equals eq. (2) (Stribeck exponent f_τ) at hand-computed points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_description.friction import FrictionModel, FrictionParams, friction_torque

PAPER = FrictionParams(viscous=0.012, coulomb=0.030, static=0.040, stribeck=20.0)


@pytest.mark.parametrize(
    "dq,expected",
    [
        # f_b q̇ + (f_s e^{−f_τ q̇²} + f_c) sgn q̇, numbers worked out by hand:
        (0.1, 0.0012 + 0.04 * 0.8187307530779818 + 0.03),      # e^{-0.2}
        (-0.2, -0.0024 - (0.04 * 0.44932896411722156 + 0.03)),  # e^{-0.8}
        (1.0, 0.012 + 0.04 * 2.061153622438558e-09 + 0.03),    # e^{-20}: Stribeck gone
        (0.0, 0.0),
    ],
)
def test_eq2_at_hand_computed_points(dq, expected):
    assert friction_torque(0.3, dq, PAPER) == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert FrictionModel([PAPER])(np.array([0.3]), np.array([dq]))[0] == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_stribeck_uses_f_tau_not_f_c():
    """The printed exponent f̂_ic would give e^{-0.03 q̇²} ≈ 1 at q̇ = 0.3; f_τ = 20 gives e^{-1.8}."""
    v = 0.3
    assert friction_torque(0.0, v, PAPER) == pytest.approx(0.012 * v + 0.04 * math.exp(-1.8) + 0.03)
    assert friction_torque(0.0, v, PAPER) < 0.012 * v + 0.04 * math.exp(-0.03 * v * v) + 0.03 - 0.02


def test_position_dependent_ripple():
    p = FrictionParams(0.0, 0.030, 0.0, 20.0, ripple_amplitude=0.003, ripple_period=0.1)
    # at q = P/4 the ripple adds a_p to the Coulomb level, at 3P/4 it removes it
    assert friction_torque(0.025, 0.5, p) == pytest.approx(0.033)
    assert friction_torque(0.075, 0.5, p) == pytest.approx(0.027)
    assert friction_torque(0.075, -0.5, p) == pytest.approx(-0.027)


def test_smooth_sign_and_width():
    w = 0.02
    assert friction_torque(0.0, w, PAPER, smooth=w) == pytest.approx(
        0.012 * w + (0.04 * math.exp(-20 * w * w) + 0.03) * math.tanh(1.0))
    assert friction_torque(0.0, 0.0, PAPER, smooth=w) == 0.0
    # far outside the width it equals the exact sign
    assert friction_torque(0.0, 0.5, PAPER, smooth=w) == pytest.approx(friction_torque(0.0, 0.5, PAPER), rel=1e-9)


@pytest.mark.parametrize("n", [2, 7, 9])   # 9 joints exercises the numpy path
@pytest.mark.parametrize("width", [0.0, 0.015])
def test_vectorised_equals_scalar_and_is_dissipative(n, width):
    rng = np.random.default_rng(n)
    params = [FrictionParams(*rng.uniform(0.005, 0.05, 3), rng.uniform(5, 30), rng.uniform(0, 0.004),
                             rng.uniform(0.05, 1.0)) for _ in range(n)]
    model = FrictionModel(params, width)
    for _ in range(20):
        q, dq = rng.uniform(-3, 3, n), rng.normal(0, 0.3, n)
        got = model(q, dq).copy()
        ref = np.array([friction_torque(q[i], dq[i], params[i], width) for i in range(n)])
        assert np.allclose(got, ref, rtol=1e-13, atol=1e-16)
        assert np.all(got * dq >= 0.0)


def test_scaled_estimate():
    s = PAPER.scaled(1.5)
    assert (s.viscous, s.coulomb, s.static, s.stribeck) == pytest.approx((0.018, 0.045, 0.06, 20.0))
