"""Link-side momentum observer: the balance against the plant's own dynamics, and the first-order
response to known external force profiles (step, sine) against the analytic discrete transfer function."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from mrm_common.errors import ParameterError
from mrm_control.momentum_observer import MomentumObserver, observer_gain
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot

ROBOTS = Path(__file__).resolve().parents[2] / "config" / "robots"
T = 1e-3
_DATA: dict = {}


@pytest.fixture(scope="module")
def models() -> dict[str, RobotModel]:
    return {name: RobotModel(load_robot(ROBOTS / f"{name}.yaml")) for name in ("planar2", "chain3")}


def prescribed(model: RobotModel, k: int, amp: float = 0.3, hz: float = 1.3):
    """q, q̇, q̈ of a smooth prescribed joint motion at t = kT (each joint a sine, own phase)."""
    t = k * T
    w = 2 * math.pi * hz
    ph = np.arange(model.n) * 0.7
    q = np.asarray(model.spec.home_q, float) + amp * np.sin(w * t + ph)
    return q, amp * w * np.cos(w * t + ph), -amp * w * w * np.sin(w * t + ph)


def sensor_torque(model: RobotModel, q, dq, ddq, f) -> np.ndarray:
    """τ_s that makes the links follow (q, q̇, q̈) under the handle force f: link rows of the augmented
    inverse dynamics minus Jᵀf — the link-side balance, whatever the motor and its friction do."""
    s = model.S
    data = _DATA.setdefault(id(model), model.aug_model.createData())
    tau_link = pin.rnea(model.aug_model, data, s @ q, s @ dq, s @ ddq)[model.link_v]
    return tau_link - model.handle_jacobian(q).T @ f


def test_link_momentum_rate_balances_the_plant(models) -> None:
    """ṗ_L = τ_s + Cᵀq̇ − g + Jᵀf on chain3 (gravity, skew axes), τ_s from the plant model's own
    sensor_torque with friction and a motor torque: central difference of p_L vs the right-hand side."""
    m = models["chain3"]
    obs = MomentumObserver(m, T)
    rng = np.random.default_rng(3)
    q, dq = np.asarray(m.spec.home_q, float) + 0.3, rng.normal(0, 0.8, m.n)
    u, fr, f = rng.normal(0, 0.05, m.n), rng.normal(0, 0.02, m.n), np.array([1.0, -2.0, 0.5])
    ddq = m.forward_dynamics(q, dq, u, f, fr)
    tau_s = m.sensor_torque(q, dq, ddq, u, fr)
    h = 1e-6
    p1 = obs.momentum_terms(q + h * dq + 0.5 * h * h * ddq, dq + h * ddq)[0]
    p0 = obs.momentum_terms(q - h * dq + 0.5 * h * h * ddq, dq - h * ddq)[0]
    lhs = (p1 - p0) / (2 * h)
    rhs = tau_s + obs.momentum_terms(q, dq)[1] + m.handle_jacobian(q).T @ f
    assert np.allclose(lhs, rhs, atol=2e-6 * (1 + np.abs(rhs).max()))


def run(model, obs, force, steps):
    """Observer on the prescribed motion with handle force ``force(k)``; τ_s delayed by obs.delay_cycles."""
    out, taus = [], []
    for k in range(steps):
        q, dq, ddq = prescribed(model, k)
        taus.append(sensor_torque(model, q, dq, ddq, force(k)))
        tau = taus[max(0, k - obs.delay_cycles)]
        out.append(obs.update(q, dq, tau))
    return np.array(out)


@pytest.mark.parametrize("name,delay", [("planar2", 1), ("chain3", 2)])
def test_step_response_is_first_order(models, name, delay) -> None:
    """A force step at sample j0: f̂ at sample j (t_j = t_k − lag) is (1 − a^(j−j0+1)) f (observable part)."""
    m = models[name]
    obs = MomentumObserver(m, T, delay_cycles=delay)
    f0, j0, steps = np.array([2.0, -1.0, 1.5]), 50, 120
    fh = run(m, obs, lambda k: f0 if k >= j0 else np.zeros(3), steps)
    obs.reset()
    motion = run(m, obs, lambda k: np.zeros(3), steps)   # r is linear in τ_s: this is the motion's share
    assert np.abs(motion[j0:]).max() < 0.02               # its O(T²) midpoint error, small
    fh = fh - motion
    lag = max(delay, 1)
    # analytic: r_j = a r_{j−1} + (1 − a) J(q_j)ᵀ f_j (the first-order filter of the joint torque the
    # force makes), f̂_j = damped J(q_j)⁻ᵀ r_j, reported lag periods later
    r = np.zeros(m.n)
    expect = {}
    for j in range(steps - lag):
        q = prescribed(m, j)[0]
        fj = f0 if j >= j0 else np.zeros(3)
        r = obs.a * r + (1 - obs.a) * (m.handle_jacobian(q).T @ fj)
        expect[j + lag] = obs.solve(q, r)
    for k in (j0 + lag, j0 + lag + 1, j0 + lag + 3, 100, 119):
        assert np.abs(fh[k] - expect[k]).max() < 1e-3, (k, fh[k], expect[k])
    jac = m.handle_jacobian(prescribed(m, 119 - lag)[0])
    assert np.linalg.norm(fh[119] - jac @ np.linalg.pinv(jac) @ f0) < 0.01 * np.linalg.norm(f0)


def test_sine_response_matches_the_discrete_first_order_filter(models) -> None:
    """f = A sin(ω t) along y on planar2: the fitted gain and phase of f̂ equal H(e^{jωT}) = (1−a)/(1 − a e^{−jωT})
    (plus the observer's reference lag of one period)."""
    m = models["planar2"]
    for kt in (0.05, 0.5):
        obs = MomentumObserver(m, T, gain_per_s=kt / T, delay_cycles=1)
        hz, amp, steps = 20.0, 1.0, 600
        w = 2 * math.pi * hz
        fh = run(m, obs, lambda k: np.array([0.0, amp * math.sin(w * k * T), 0.0]), steps)[:, 1]
        obs.reset()
        fh = fh - run(m, obs, lambda k: np.zeros(3), steps)[:, 1]
        k = np.arange(250, steps)
        t_ref = (k - 1) * T                         # f̂ refers to t_j = t_k − T
        basis = np.column_stack([np.sin(w * t_ref), np.cos(w * t_ref)])
        (s, c), *_ = np.linalg.lstsq(basis, fh[k], rcond=None)
        measured = complex(s, c)                    # A·H: sin → Re, cos → Im
        a = obs.a
        expect = amp * (1 - a) / (1 - a * np.exp(-1j * w * T))
        assert abs(measured - expect) < 0.01 * abs(expect), (kt, measured, expect)


def test_bad_input_holds_and_parameters_are_checked(models) -> None:
    m = models["planar2"]
    obs = MomentumObserver(m, T)
    assert obs.gain_per_s == pytest.approx(observer_gain(T))
    f = obs.update(np.array(m.spec.home_q, float), np.zeros(2), np.array([np.nan, 0.0]))
    assert np.all(f == 0.0) and obs.rejected_inputs == 1
    for kwargs in ({"gain_per_s": 0.0}, {"gain_per_s": 1e5}, {"delay_cycles": -1}, {"damping_m": -1.0}):
        with pytest.raises(ParameterError):
            MomentumObserver(m, T, **kwargs)
    with pytest.raises(ParameterError):
        obs.set_offset([0.0])


# ---------------------------------------------------------------------------------- τ_s jump correction
def test_jump_matrix_planar2_is_the_rotor_split(models) -> None:
    """planar2 (parallel vertical axes; rotor 2 rides on link 1): the rotor spin momenta are
    σ₁ = I_m γ q̇₁, σ₂ = I_m (q̇₁ + γ q̇₂), i.e. σ = D q̇ with D = I_m [[γ, 0], [1, γ]], and
    τ_s,i = γ(u_i − f_r,i − σ̇_i). A step Δe of the output torques changes q̈ by M⁻¹Δe only, so
    Δτ_s = (I − Γ D M⁻¹) Δe — written out by hand, against the observer's [M_aug S]_links M⁻¹."""
    m = models["planar2"]
    i_m, g = m.rotor_inertias, m.gear_ratios
    assert np.allclose(i_m, i_m[0]) and np.allclose(g, g[0])
    d = i_m[0] * np.array([[g[0], 0.0], [1.0, g[0]]])
    for q in ([0.0, 1.5], [0.7, -0.4]):
        q = np.array(q)
        expected = np.eye(2) - np.diag(g) @ d @ np.linalg.inv(m.mass_matrix(q))
        assert np.allclose(MomentumObserver(m, T).jump_matrix(q), expected, atol=1e-12)


@pytest.mark.parametrize("name", ["planar2", "chain3"])
def test_jump_matrix_matches_the_plant_sensor_torque(models, name) -> None:
    """B Δe equals the change of the plant model's τ_s (rnea-based, with friction) when only the
    command changes at a state: forward dynamics under e and e + Δe, sensor_torque of each."""
    m = models[name]
    rng = np.random.default_rng(7)
    q, dq = np.asarray(m.spec.home_q, float) + rng.normal(0, 0.3, m.n), rng.normal(0, 0.5, m.n)
    u, du, fr = rng.normal(0, 0.05, m.n), rng.normal(0, 0.01, m.n), rng.normal(0, 0.02, m.n)
    f = np.array([0.5, -1.0, 0.3])
    tau0 = m.sensor_torque(q, dq, m.forward_dynamics(q, dq, u, f, fr), u, fr)
    tau1 = m.sensor_torque(q, dq, m.forward_dynamics(q, dq, u + du, f, fr), u + du, fr)
    b = MomentumObserver(m, T).jump_matrix(q)
    assert np.allclose(tau1 - tau0, b @ (m.gear_ratios * du), atol=1e-9)


def test_jump_correction_removes_the_command_chatter_error(models) -> None:
    """Plant steps by RK2 (planar2, no friction, exact sensors): a command that
    changes every period (a PD on a sine plus ±0.2 N·m chatter) and a constant handle force; τ_s(t_k⁻) is
    read at t_k (delay 0: the observer balances sample j = k − 1 once q_k is in). Without the
    applied command f̂ carries ½BΔe of every change; with it the error is ≥ 5× smaller."""
    m = models["planar2"]
    rng = np.random.default_rng(11)
    f = np.array([1.0, -0.5, 0.0])
    q, dq = np.asarray(m.spec.home_q, float), np.zeros(m.n)
    h = T / 20
    plain, corrected = MomentumObserver(m, T, delay_cycles=0), MomentumObserver(m, T, delay_cycles=0)
    err_plain, err_corr = [], []
    tau_prev = sensor_torque(m, q, dq, np.zeros(m.n), f)
    e_prev = np.zeros(m.n)
    for k in range(400):
        qd = np.asarray(m.spec.home_q, float) + 0.2 * np.sin(2 * math.pi * 1.0 * k * T)
        e = 40.0 * (qd - q) - 4.0 * dq + rng.normal(0, 0.2, m.n)
        # τ_s sampled at t_k⁻ (under the previous command e_{k−1}, which is also the applied effort)
        fp, fc = plain.update(q, dq, tau_prev), corrected.update(q, dq, tau_prev, e_prev)
        if k > 100:
            err_plain.append(fp - f)
            err_corr.append(fc - f)
        for _ in range(20):                      # RK2 over [t_k, t_k+1) under e (substeps)
            a1 = m.forward_dynamics(q, dq, e / m.gear_ratios, f)
            qm, dqm = q + 0.5 * h * dq, dq + 0.5 * h * a1
            a2 = m.forward_dynamics(qm, dqm, e / m.gear_ratios, f)
            q, dq = q + h * dqm, dq + h * a2
        ddq = m.forward_dynamics(q, dq, e / m.gear_ratios, f)
        tau_prev = m.sensor_torque(q, dq, ddq, e / m.gear_ratios)
        e_prev = e
    rms = lambda x: float(np.sqrt(np.mean(np.sum(np.square(x), axis=1))))
    assert rms(err_corr) * 5.0 < rms(err_plain)
    assert rms(err_corr) < 0.02


def test_applied_effort_bad_input_is_rejected(models) -> None:
    obs = MomentumObserver(models["planar2"], T)
    q = np.asarray(models["planar2"].spec.home_q, float)
    obs.update(q, np.zeros(2), np.zeros(2), np.array([np.nan, 0.0]))
    obs.update(q, np.zeros(2), np.zeros(2), np.zeros(3))
    assert obs.rejected_inputs == 2
