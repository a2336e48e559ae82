"""f̂ = J⁻ᵀ(τ_link − τ_s) against forces applied to the emulated plant's own dynamics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mrm_common.errors import ParameterError
from mrm_control.force_estimate import ForceEstimator
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot

ROBOTS = Path(__file__).resolve().parents[2] / "config" / "robots"
T = 1e-3
BW = {"acceleration_bandwidth_hz": 50.0}  # accuracy tests: the smoother open-loop setting


@pytest.fixture(scope="module")
def models() -> dict[str, RobotModel]:
    return {name: RobotModel(load_robot(ROBOTS / f"{name}.yaml")) for name in ("planar2", "chain3")}


def observable(model: RobotModel, q: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The part of f the joint torques can see: its projection on the range of J (drops a planar arm's z)."""
    jac = model.handle_jacobian(q)
    return jac @ np.linalg.pinv(jac) @ f


@pytest.mark.parametrize("name", ["planar2", "chain3"])
def test_static_force_is_recovered(models, name: str) -> None:
    m = models[name]
    q = np.asarray(m.spec.home_q, float) + 0.2
    f = np.array([1.5, -2.0, 0.8])
    # motor torque that holds the arm still against gravity and the human: M·0 + h = γ u + Jᵀ f
    u = (m.bias(q, np.zeros(m.n)) - m.handle_jacobian(q).T @ f) / m.gear_ratios
    assert np.allclose(m.forward_dynamics(q, np.zeros(m.n), u, f), 0.0, atol=1e-9)
    tau_s = m.sensor_torque(q, np.zeros(m.n), np.zeros(m.n), u)
    est = ForceEstimator(m, T)
    for _ in range(20):
        f_hat = est.update(q, np.zeros(m.n), tau_s)
    assert np.allclose(f_hat, observable(m, q, f), atol=1e-3)
    if name == "chain3":
        assert np.allclose(f_hat, f, atol=1e-3)  # a spatial 3-joint chain sees all three components
    else:
        assert abs(f_hat[2]) < 1e-9              # the planar arm cannot feel a vertical force


def simulate(m: RobotModel, seconds: float, force, torque_delay: int = 0, substeps: int = 10):
    """Integrate the plant's dynamics (semi-implicit Euler, T/substeps) while a PD with gravity
    compensation moves every joint 0.1 rad at 1.3 Hz about home against a known handle force;
    return per-cycle (q, q̇, τ_s delayed by ``torque_delay`` cycles, f)."""
    home = np.asarray(m.spec.home_q, float)
    q = home.copy()
    dq = np.zeros(m.n)
    h = T / substeps
    out = []
    taus = []
    w = 2 * math.pi * 1.3
    for k in range(int(seconds / T)):
        t = k * T
        q_ref = home + 0.1 * np.sin(w * t + np.arange(m.n))
        dq_ref = 0.1 * w * np.cos(w * t + np.arange(m.n))
        u = (m.gravity(q) + 200.0 * (q_ref - q) + 20.0 * (dq_ref - dq)) / m.gear_ratios
        f = force(t)
        ddq = m.forward_dynamics(q, dq, u, f)
        taus.append(m.sensor_torque(q, dq, ddq, u))
        out.append((q.copy(), dq.copy(), taus[max(0, k - torque_delay)], f))
        for _ in range(substeps):
            ddq = m.forward_dynamics(q, dq, u, f)
            dq = dq + h * ddq
            q = q + h * dq
    return out


def run_estimator(est: ForceEstimator, m: RobotModel, data) -> float:
    """Max |f̂ − observable f| after a 0.3 s transient [N]."""
    errs = []
    for k, (q, dq, tau_s, f) in enumerate(data):
        f_hat = est.update(q, dq, tau_s)
        if k * T > 0.3:
            errs.append(np.linalg.norm(f_hat - observable(m, q, f)))
    return float(max(errs))


@pytest.mark.parametrize("name", ["planar2", "chain3"])
def test_moving_force_is_recovered(models, name: str) -> None:
    m = models[name]
    force = lambda t: np.array([1.0 + 0.5 * math.sin(2 * math.pi * 0.7 * t), -0.8, 0.4])  # noqa: E731
    data = simulate(m, 1.5, force)
    qs = np.array([d[0] for d in data])
    assert np.ptp(qs, axis=0).min() > 0.1  # every joint really moves (> 0.1 rad)
    err = run_estimator(ForceEstimator(m, T, **BW), m, data)
    assert err < 0.05  # N (measured 0.02-0.03: the common 2/ω filter delay and its nonlinear mismatch)


def test_carried_rotors_matter(models) -> None:
    """The links-only model ignores the reaction of rotor 2 on link 1: measurably worse while accelerating."""
    m = models["planar2"]
    data = simulate(m, 1.0, lambda t: np.array([0.5, 0.5, 0.0]))
    exact = run_estimator(ForceEstimator(m, T, model_terms="links+rotors", **BW), m, data)
    links = run_estimator(ForceEstimator(m, T, model_terms="links", **BW), m, data)
    assert exact < 0.5 * links


def test_one_cycle_old_torque_reading(models) -> None:
    """The plant's τ_s is one period old: the estimate stays accurate with or without alignment."""
    m = models["planar2"]
    data = simulate(m, 1.0, lambda t: np.array([0.5, 0.3, 0.0]), torque_delay=1)
    for delay in (0, 1):
        assert run_estimator(ForceEstimator(m, T, delay_cycles=delay, **BW), m, data) < 0.05


def test_consistent_filtering_beats_raw_terms(models) -> None:
    """Filtering q, q̇, τ_s like q̈ (one delay for every term) is the better default."""
    m = models["planar2"]
    data = simulate(m, 1.0, lambda t: np.array([0.5, 0.3, 0.0]))
    assert run_estimator(ForceEstimator(m, T, **BW), m, data) < 0.5 * run_estimator(
        ForceEstimator(m, T, consistent=False, **BW), m, data)


def test_non_finite_input_holds_the_last_estimate(models) -> None:
    m = models["planar2"]
    est = ForceEstimator(m, T)
    q = np.asarray(m.spec.home_q, float)
    good = est.update(q, np.zeros(2), np.array([0.1, -0.2]))
    held = est.update(q, np.zeros(2), np.array([np.nan, 0.0]))
    held2 = est.update(np.array([np.inf, 0.0]), np.zeros(2), np.zeros(2))
    held3 = est.update(q, np.zeros(3), np.zeros(2))
    assert est.rejected_inputs == 3
    for h in (held, held2, held3):
        assert np.array_equal(h, good) and np.isfinite(h).all()


@pytest.mark.parametrize("kwargs,key", [({"model_terms": "magic"}, "model_terms"), ({"damping_m": -1.0}, "damping_m"),
                                        ({"delay_cycles": -1}, "delay_cycles"),
                                        ({"acceleration_bandwidth_hz": 0.0}, "bandwidth_hz")])
def test_bad_parameters_named(models, kwargs, key) -> None:
    with pytest.raises(ParameterError, match=key):
        ForceEstimator(models["planar2"], T, **kwargs)
