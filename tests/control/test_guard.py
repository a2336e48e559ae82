"""Divergence guard: the trust-region decision against numpy's norm, latching, state bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_control.guard import DivergenceGuard


def guard(radius: float = 2.0, w0=(1.0, 2.0, 2.0)) -> DivergenceGuard:
    return DivergenceGuard(0.1, 5.0, radius, 1e3, list(w0))


def test_trust_region_matches_the_euclidean_distance():
    """‖W − W₀‖ > radius·‖W₀‖ (‖W₀‖ = 3 here) decided as numpy's norm decides it, away from the boundary."""
    rng = np.random.default_rng(4)
    w0 = np.array([1.0, 2.0, 2.0])
    for _ in range(500):
        w = w0 + rng.normal(scale=4.0, size=3)
        d = float(np.linalg.norm(w - w0))
        if abs(d - 6.0) < 1e-9:
            continue
        g = guard()
        assert g.check_learning(list(w), 1.0, 0.5) == (d > 6.0)
        if d > 6.0:
            assert "trust region" in g.reason and f"{d:.3g}" in g.reason


def test_non_finite_inputs_trip_and_the_trip_latches():
    g = guard()
    assert g.check_learning([1.0, math.nan, 2.0], 1.0, 0.0) and "non-finite critic weight" in g.reason
    assert g.check_learning([1.0, 2.0, 2.0], 1.0, 0.0)  # latched: still tripped on good weights
    g.clear()
    assert not g.check_learning([1.0, 2.0, 2.0], 1.0, 0.0)
    assert guard().check_learning([1.0, 2.0, 2.0], math.inf, 0.0)
    assert guard().check_learning([1.0, 2.0, 2.0], 1.0, 2e3)  # |e_ic| above max_residual


@pytest.mark.parametrize("e,de,tripped", [(0.05, 1.0, False), (0.2, 0.0, True), (0.0, -6.0, True),
                                          (math.nan, 0.0, True)])
def test_state_bounds(e, de, tripped):
    assert guard().check_state(e, de) is tripped


def test_inadmissible_consequents_trip():
    g = DivergenceGuard(0.1, 5.0, 2.0, 1e3, [1.0] * 6)
    assert not g.check_weights([1.0, 1.0, 1.0, 1.0, 1.0, 1.0], 2)
    assert g.check_weights([1.0, 1.0, 1.0, 1.0, 0.0, 1.0], 2) and "rule 1" in g.reason
