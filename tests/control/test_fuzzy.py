"""Fuzzy basis (eqs. 19-21, Table 1): partition of unity, gradients vs finite differences, limits."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_control.fuzzy import (N_FEATURES, FuzzyQuadraticBasis, PolynomialBasis, dense, membership_vector,
                               quadratic_weights, rule_strengths, table1_output)

RNG = np.random.default_rng(7)
# points away from the kinks at -1, 0, 1 (one-sided derivatives there)
POINTS = [(s1, s2) for s1, s2 in RNG.uniform(-2.5, 2.5, size=(300, 2))
          if min(abs(s1), abs(abs(s1) - 1), abs(s2), abs(abs(s2) - 1)) > 1e-3]


def _dense(basis, s1, s2):
    idx, phi, d1, d2 = basis.features(s1, s2)
    n = basis.n_features
    return np.array(dense(idx, phi, n)), np.array(dense(idx, d1, n)), np.array(dense(idx, d2, n))


@pytest.mark.parametrize("s", np.linspace(-3.0, 3.0, 61))
def test_memberships_partition_unity_and_triangles(s):
    mu = membership_vector(s)
    assert sum(mu) == pytest.approx(1.0, abs=1e-15)
    assert all(0.0 <= m <= 1.0 for m in mu)
    # triangle shapes: Zero peaks at 0 and vanishes at |s| >= 1; Positive is a shoulder from 0 to 1
    assert mu[1] == pytest.approx(max(0.0, 1.0 - abs(s)))
    assert mu[0] == pytest.approx(min(1.0, max(0.0, s)))
    assert mu[2] == pytest.approx(min(1.0, max(0.0, -s)))


def test_rule_strengths_partition_of_unity_everywhere():
    for s1, s2 in RNG.uniform(-3, 3, size=(500, 2)):
        d = rule_strengths(s1, s2)
        assert sum(d) == pytest.approx(1.0, abs=1e-12)
        assert min(d) >= 0.0
        # the features' consequent-free sum: Σ_k φ_{3k+j} = m_j (s1², s1 s2, s2²)
        phi = _dense(FuzzyQuadraticBasis, s1, s2)[0].reshape(9, 3).sum(axis=0)
        assert phi == pytest.approx([s1 * s1, s1 * s2, s2 * s2], rel=1e-12, abs=1e-15)


def test_gradients_match_finite_differences():
    h = 1e-6
    for basis in (FuzzyQuadraticBasis, PolynomialBasis):
        for s1, s2 in POINTS:
            _, d1, d2 = _dense(basis, s1, s2)
            fd1 = (_dense(basis, s1 + h, s2)[0] - _dense(basis, s1 - h, s2)[0]) / (2 * h)
            fd2 = (_dense(basis, s1, s2 + h)[0] - _dense(basis, s1, s2 - h)[0]) / (2 * h)
            np.testing.assert_allclose(d1, fd1, rtol=1e-5, atol=1e-7)
            np.testing.assert_allclose(d2, fd2, rtol=1e-5, atol=1e-7)


def test_one_sided_gradient_at_kinks_is_right_derivative():
    h = 1e-7
    for s1 in (-1.0, 0.0, 1.0):
        for s2 in (0.3, -0.6):
            _, d1, _ = _dense(FuzzyQuadraticBasis, s1, s2)
            fd = (_dense(FuzzyQuadraticBasis, s1 + h, s2)[0] - _dense(FuzzyQuadraticBasis, s1, s2)[0]) / h
            np.testing.assert_allclose(d1, fd, rtol=1e-4, atol=1e-5)


def test_identical_consequents_give_exact_quadratic_form():
    w = quadratic_weights(1.7, 0.4, 0.9)
    for s1, s2 in RNG.uniform(-3, 3, size=(200, 2)):
        phi, d1, d2 = _dense(FuzzyQuadraticBasis, s1, s2)
        assert np.dot(w, phi) == pytest.approx(1.7 * s1 ** 2 + 0.4 * s1 * s2 + 0.9 * s2 ** 2, rel=1e-12)
        assert np.dot(w, d2) == pytest.approx(0.4 * s1 + 1.8 * s2, rel=1e-9, abs=1e-12)


def test_outside_the_membership_range_only_one_rule_fires():
    idx, phi, _, _ = FuzzyQuadraticBasis.features(4.0, -7.0)
    assert len(idx) == 3 and idx[0] // 3 == 3 * 0 + 2  # Positive e, Negative ė
    assert phi == pytest.approx([16.0, -28.0, 49.0])
    assert N_FEATURES == 27


def test_table1_singleton_output_is_odd_and_follows_the_rule_base():
    assert table1_output(2.0, 2.0) == 1.0       # Positive, Positive -> positive big
    assert table1_output(-2.0, -2.0) == -1.0    # Negative, Negative -> negative big
    assert table1_output(2.0, -2.0) == 0.0      # Positive, Negative -> zero
    assert table1_output(0.0, 2.0) == 0.5       # Zero, Positive -> positive small
    for s1, s2 in RNG.uniform(-2, 2, size=(50, 2)):
        assert table1_output(s1, s2) == pytest.approx(-table1_output(-s1, -s2), abs=1e-12)
