"""Window identifier: exact for a zero-order-hold double integrator, projection, no learning at rate 0."""

from __future__ import annotations

import math

import pytest

from mrm_common.errors import ParameterError
from mrm_control.identifier import WindowIdentifier

T = 1e-3


def closed_loop(idf: WindowIdentifier, d: tuple[float, float], steps: int, cancel: bool = True) -> float:
    """ë = a + d₁ φ₁ + d₂ φ₂ (exact ZOH integration), a = PD − θᵀφ; returns the last |e|."""
    e = de = 0.0
    for k in range(steps):
        idf.observe(e)
        t = k * T
        phi = (math.copysign(1.0, math.sin(2 * math.pi * t)), math.cos(3.0 * t))
        bias = sum(th * f for th, f in zip(idf.theta, phi)) if cancel else 0.0
        a = -4e4 * e - 300.0 * de - bias
        idf.push([a, *phi])
        acc = a + d[0] * phi[0] + d[1] * phi[1]
        e += de * T + 0.5 * acc * T * T
        de += acc * T
    return abs(e)


def test_recovers_the_disturbance_weights_exactly():
    idf = WindowIdentifier(27, T, 0.05, 0.1, [-5.0, -5.0], [5.0, 5.0])
    e_end = closed_loop(idf, (3.0, -1.5), 12000)
    assert idf.theta == pytest.approx([3.0, -1.5], abs=1e-3)
    assert e_end < 1e-7            # the cancelled disturbance leaves no error
    assert abs(idf.discrepancy) < 1e-2


def test_projection_bounds_the_weights():
    idf = WindowIdentifier(27, T, 0.05, 0.1, [-1.0, -1.0], [1.0, 1.0])
    closed_loop(idf, (3.0, -1.5), 6000)
    assert idf.theta[0] == 1.0 and -1.0 <= idf.theta[1] <= 1.0


def test_rate_zero_learns_nothing_but_measures_the_discrepancy():
    idf = WindowIdentifier(10, T, 0.0, 0.1, [-5.0, -5.0], [5.0, 5.0])
    closed_loop(idf, (3.0, 0.0), 1750, cancel=False)   # window well inside a half period of φ₁
    assert idf.theta == [0.0, 0.0]
    assert abs(abs(idf.discrepancy) - 3.0) < 1e-6   # |φ₁| = 1 over the window: the mean discrepancy is d₁


def test_bad_construction_is_refused():
    with pytest.raises(ParameterError, match="window"):
        WindowIdentifier(1, T, 0.1, 0.1, [0.0], [1.0])
    with pytest.raises(ParameterError, match="bounds"):
        WindowIdentifier(5, T, 0.1, 0.1, [1.0], [0.0])
    with pytest.raises(ParameterError, match="reference"):
        WindowIdentifier(5, T, 0.1, 0.0, [0.0], [1.0])


def test_ring_buffer_equals_the_window_regression_written_out():
    """Independent oracle: y_k and Ψ_k from their definitions (explicit sums over the stored history)."""
    import numpy as np

    rng = np.random.default_rng(8)
    n, p = 7, 3
    idf = WindowIdentifier(n, T, 0.0, 0.1, [-5.0] * p, [5.0] * p)   # rate 0: θ stays, ε is the plain residual
    idf.theta = [0.3, -0.2, 0.5]
    es, rows = [], []
    for k in range(60):
        e = float(rng.normal(scale=1e-4))
        disc = idf.observe(e)
        es.append(e)
        if k >= n + 1:
            y = (es[k] - es[k - 1] - es[k - n] + es[k - n - 1]) / T
            window = np.array(rows[k - n - 1:k])                 # rows k−N−1 … k−1
            c = np.ones(n + 1)
            c[0] = c[-1] = 0.5
            psi = T * c @ window
            eps = y - psi[0] - np.dot(idf.theta, psi[1:])
            assert disc == pytest.approx(eps / (n * T), rel=1e-9, abs=1e-9)
        else:
            assert disc == 0.0
        row = list(rng.normal(size=p + 1))
        idf.push(row)
        rows.append(row)
