"""The critically damped state-variable filter behind q̂̇, q̂̈ and the force estimate's q̈."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

from mrm_common.errors import ParameterError
from mrm_control.filters import CriticalSvf, svf_frequency_response


@pytest.mark.parametrize("f_signal", [0.5, 1.0, 3.0])
def test_derivatives_of_a_sinusoid(f_signal: float) -> None:
    """Steady state against the analytic transfer function: ẋ_f = jω H U, ẍ_f = −ω² H U."""
    period, bw = 1e-3, 30.0
    svf = CriticalSvf(1, bw, period)
    w = 2 * math.pi * f_signal
    amp = 0.2
    t = np.arange(int(4.0 / period)) * period
    vel, acc = [], []
    for tk in t:
        svf.update([amp * math.sin(w * tk)])
        vel.append(svf.v[0])
        acc.append(svf.a[0])
    tail = t > 2.0
    h = svf_frequency_response(w, svf.omega)
    # The held sample u_k acts over [t_k, t_k+T) (half a period late on average) and the states are
    # read at t_k+T: ẋ_f is T/2 ahead of t_k; the reported ẍ_f is the mean over the period (centred
    # at t_k + T/2), so it has no net shift.
    hv = h * cmath.exp(1j * w * period / 2)
    expect_v = amp * w * np.abs(hv) * np.cos(w * t + cmath.phase(hv))
    expect_a = -amp * w * w * np.abs(h) * np.sin(w * t + cmath.phase(h))
    err_v = np.max(np.abs(np.array(vel)[tail] - expect_v[tail]))
    err_a = np.max(np.abs(np.array(acc)[tail] - expect_a[tail]))
    assert err_v < 0.01 * amp * w
    assert err_a < 0.03 * amp * w * w
    # and the derivative itself is close to the true one, up to the documented 2/ω delay
    true_v = amp * w * np.cos(w * (t - 2.0 / svf.omega))
    assert np.max(np.abs(np.array(vel)[tail] - true_v[tail])) < 0.05 * amp * w


def test_constant_input_settles_without_a_start_spike() -> None:
    svf = CriticalSvf(2, 20.0, 1e-3)
    for _ in range(5):
        v = svf.update([1.5, -0.3])
        assert v == [0.0, 0.0]  # primed at the first sample: at rest
    svf.reset()
    svf.update([0.0, 0.0])
    for _ in range(2000):
        svf.update([1.0, 2.0])
    assert svf.x == pytest.approx([1.0, 2.0], abs=1e-9)
    assert svf.v == pytest.approx([0.0, 0.0], abs=1e-6)
    assert svf.a == pytest.approx([0.0, 0.0], abs=1e-4)


def test_ramp_velocity_is_exact_after_transient() -> None:
    """A ramp of slope c: ẋ_f → c exactly (type-2 response of the critically damped filter)."""
    svf = CriticalSvf(1, 10.0, 1e-3)
    for k in range(3000):
        svf.update([0.7 * k * 1e-3])
    assert svf.v[0] == pytest.approx(0.7, rel=1e-3)  # staircase ripple at the sampling instants


def test_stable_at_coarse_sampling() -> None:
    """Exact discretisation: stable even when ω·T ≫ 1 (a forward-Euler filter would blow up)."""
    svf = CriticalSvf(1, 1000.0, 1e-2)
    rng = np.random.default_rng(0)
    for _ in range(1000):
        svf.update([float(rng.uniform(-1, 1))])
        assert all(math.isfinite(v) for v in svf.x + svf.v + svf.a)
        assert abs(svf.x[0]) < 2.0


@pytest.mark.parametrize("kwargs,key", [({"n": 0}, "n"), ({"bandwidth_hz": 0.0}, "bandwidth_hz"),
                                        ({"period_s": float("nan")}, "period_s")])
def test_bad_parameters_named(kwargs, key) -> None:
    args = {"n": 1, "bandwidth_hz": 10.0, "period_s": 1e-3} | kwargs
    with pytest.raises(ParameterError, match=key):
        CriticalSvf(**args)
