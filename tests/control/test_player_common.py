"""The players' reference stage (``player_common.DesiredTrajectory``): the intention of tick k−1
evaluated at the measurement's time t_k (docs/algorithm.md D10).

Oracles: a polynomial intention (the Taylor expansion is exact for a quadratic), a sine (the error is
third order in Δt), and the closed loop of a double integrator whose reference arrives one period late
(with the lead it tracks the reference itself, without it lags by ≈ T·q̇_d)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_common.signals import IntentionSample, JointMeasurement
from mrm_control.factory import scenario_controller_params
from mrm_control.player_common import MAX_LEAD_PERIODS, DesiredTrajectory, JointInput

T = 1e-3
T_NS = 1_000_000


def _intent(t_s: float, q: float, v: float, a: float) -> IntentionSample:
    return IntentionSample(int(round(t_s * 1e9)), np.array([q]), np.array([v]), np.array([a]), np.zeros(3))


def test_a_quadratic_intention_is_evaluated_exactly_at_the_measurement_time():
    # q(t) = 0.2 + 0.5 t − 3 t²: exact by its second-order expansion
    def q(t):
        return 0.2 + 0.5 * t - 3.0 * t * t

    def v(t):
        return 0.5 - 6.0 * t

    d = DesiredTrajectory(1, True, MAX_LEAD_PERIODS * T)
    t0 = 0.7
    got = d(_intent(t0, q(t0), v(t0), -6.0), 0.0, int(round((t0 + T) * 1e9)))
    assert got == pytest.approx((q(t0 + T), v(t0 + T), -6.0), abs=1e-12)
    # without the lead: q̂ as published (one period late)
    plain = DesiredTrajectory(1, False)
    assert plain(_intent(t0, q(t0), v(t0), -6.0), 0.0, int(round((t0 + T) * 1e9))) == (q(t0), v(t0), -6.0)


def test_the_lead_is_bounded_and_never_negative():
    d = DesiredTrajectory(1, True, MAX_LEAD_PERIODS * T)
    it = _intent(1.0, 0.1, 2.0, 0.0)
    # an intention 50 periods old is extrapolated MAX_LEAD_PERIODS periods only
    qd, vd, _ = d(it, 0.0, it.stamp_ns + 50 * T_NS)
    assert qd == pytest.approx(0.1 + 2.0 * MAX_LEAD_PERIODS * T, abs=1e-12) and vd == 2.0
    # an intention newer than the measurement (clock skew) is not extrapolated backwards
    assert d(it, 0.0, it.stamp_ns - T_NS)[0] == 0.1
    # a non-finite intention still holds the last reference
    bad = _intent(1.001, math.nan, 0.0, 0.0)
    assert d(bad, 0.0, bad.stamp_ns + T_NS) == (0.1, 0.0, 0.0)


def test_the_lead_error_on_a_sine_is_third_order_in_the_period():
    w, amp = 2 * math.pi * 1.5, 0.1
    d = DesiredTrajectory(1, True, 10 * T)
    worst = {}
    for periods in (1, 2, 4):
        dt = periods * T
        d.max_lead_ns = int(round(dt * 1e9))
        err = 0.0
        for t in np.linspace(0.0, 1.0, 97):
            it = _intent(t, amp * math.sin(w * t), amp * w * math.cos(w * t), -amp * w * w * math.sin(w * t))
            qd, _, _ = d(it, 0.0, it.stamp_ns + int(round(dt * 1e9)))
            err = max(err, abs(qd - amp * math.sin(w * (t + dt))))
        worst[periods] = err
        assert err <= amp * (w * dt) ** 3 / 6 * 1.01
    # doubling the lead multiplies the error by ≈ 8 (third order), where a hold's would double
    assert 6.0 < worst[2] / worst[1] < 10.0 and 6.0 < worst[4] / worst[2] < 10.0


def test_a_reference_one_period_late_is_tracked_without_the_lag():
    # rotor-only double integrator under the stage's PD: ẍ = kp (q_d − x) + kd (q̇_d − ẋ) + q̈_d
    w, amp = 2 * math.pi, 0.1
    kp, kd = 200.0 ** 2, 2 * 0.75 * 200.0
    rms = {}
    for lead in (False, True):
        stage = JointInput(1, 0.0, T, extrapolate=lead)
        x, dx, prev, errs = 0.0, amp * w, None, []
        for k in range(3000):
            t = k * T
            q, dq, _, qd, vd, ad = stage.read(JointMeasurement(k * T_NS, x, dx, 0.0), prev)
            errs.append(x - amp * math.sin(w * t))          # against the reference at the same time
            acc = kp * (qd - q) + kd * (vd - dq) + ad
            for _ in range(10):
                dx += acc * T / 10
                x += dx * T / 10
            prev = _intent(t, amp * math.sin(w * t), amp * w * math.cos(w * t), -amp * w * w * math.sin(w * t))
        rms[lead] = float(np.sqrt(np.mean(np.square(errs[1000:]))))
    lag = amp * w * T / math.sqrt(2)                       # a one-period lag: RMS of T·q̇_d
    assert rms[False] == pytest.approx(lag, rel=0.15)
    assert rms[True] < 0.1 * rms[False], rms


@pytest.mark.parametrize("source, lockstep, expected", [("measured", True, True), ("estimated", True, False),
                                                       ("measured", False, False), ("estimated", False, False)])
def test_the_default_follows_the_force_source_and_the_mode(source, lockstep, expected):
    class Sc(dict):
        pass

    sc = Sc(controller={"name": "fuzzy_nzsg", "params": {}}, human={"force_source": source})
    assert scenario_controller_params(sc, lockstep).get("intention_extrapolation", True) is expected
    # a value the scenario gives wins
    sc["controller"]["params"] = {"intention_extrapolation": True}
    assert scenario_controller_params(sc, lockstep)["intention_extrapolation"] is True
