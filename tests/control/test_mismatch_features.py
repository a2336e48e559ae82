"""Mismatch features: θ = x on every friction term gives exactly x × the compensator's friction model."""

from __future__ import annotations

import pytest

from mrm_control.compensator import JointEstimate, friction_estimate
from mrm_control.mismatch_features import MISMATCH_LABELS, N_MISMATCH, MismatchFeatures

EST = JointEstimate(1, 1, 100.0, 1.2e-5, 0.012, 0.03, 0.04, 20.0, 0.12)
EPS = 0.03


@pytest.mark.parametrize("v", [-0.8, -0.2, -0.01, 0.0, 0.004, 0.1, 0.5, 2.0])
def test_friction_rules_reproduce_the_relative_friction_error(v):
    phi = MismatchFeatures(EST, EPS)(v, 0.0, 0.0)
    x = 0.37
    theta = [x] * 6 + [0.0, 0.0]
    bias = sum(t * f for t, f in zip(theta, phi))
    # a plant with (1 + x) × the modelled friction adds −g x f̂(v) to the error acceleration
    assert bias == pytest.approx(-EST.g * x * friction_estimate(EST, v, EPS), rel=1e-9, abs=1e-9)


def test_direction_rules_are_a_partition_and_feed_forward_terms_scale():
    f = MismatchFeatures(EST, EPS)
    assert len(MISMATCH_LABELS) == N_MISMATCH == len(f(0.1, 0.0, 0.0))
    # P and N Coulomb rules with opposite weights make a constant (sensor offset-like) bias
    for v in (-1.0, -0.02, 0.0, 0.02, 1.0):
        phi = f(v, 0.0, 0.0)
        assert phi[0] * 1.0 + phi[3] * -1.0 == pytest.approx(-EST.g * EST.friction_coulomb)
    phi = f(0.0, 2e-3, 5e-3)
    assert phi[6] == pytest.approx(-EST.g * 2e-3) and phi[7] == pytest.approx(-EST.g * 5e-3)
    assert f.reference_acceleration == pytest.approx(EST.g * (0.03 + 0.04))
