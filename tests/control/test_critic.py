"""Critic: analytic CARE/Lyapunov vs independent numerics; online learning converges to the Riccati solution."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_common.signals import IntentionSample, JointMeasurement
from mrm_control.compensator import JointEstimate
from mrm_control.critic import CostDesign, care_double_integrator, lyapunov_closed_loop
from mrm_control.player import FuzzyNzsgPlayer

A = np.array([[0.0, 1.0], [0.0, 0.0]])
B = np.array([[0.0], [1.0]])


def lyap_numpy(Acl: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Solve AclᵀP + P Acl + C = 0 by vectorisation (independent of the code under test)."""
    n = Acl.shape[0]
    eye = np.eye(n)
    K = np.kron(eye, Acl.T) + np.kron(Acl.T, eye)
    return np.linalg.solve(K, -C.reshape(-1)).reshape(n, n)


def care_kleinman(Q: np.ndarray, R: float, K0: np.ndarray, iters: int = 60) -> np.ndarray:
    """CARE by Kleinman's policy iteration from a stabilising K0."""
    K = K0
    for _ in range(iters):
        Acl = A - B @ K
        P = lyap_numpy(Acl, Q + K.T @ K * R)
        K = (B.T @ P) / R
    return P


def design_qr(wn: float, zeta: float) -> tuple[np.ndarray, float]:
    """Q, R of the documented design (acceleration units): Q_e = ω⁴, Q_v = ω²(4ζ²−2), R = 1."""
    return np.diag([wn ** 4, wn ** 2 * (4 * zeta ** 2 - 2)]), 1.0


@pytest.mark.parametrize("q_e,q_v,r", [(1e8, 5600.0, 1.0), (3.0, 0.5, 2.0), (1.0, 0.0, 0.1)])
def test_care_matches_kleinman(q_e, q_v, r):
    P = care_kleinman(np.diag([q_e, q_v]), r, np.array([[10.0 * math.sqrt(math.sqrt(q_e / r)) ** 2, 30.0]]))
    p11, p12, p22 = care_double_integrator(q_e, q_v, r)
    np.testing.assert_allclose([[p11, p12], [p12, p22]], P, rtol=1e-9)


def test_lyapunov_matches_vectorised_solution():
    kp, kd = 1e4, 160.0
    C = np.array([[3.0, 0.7], [0.7, 2.0]])
    P = lyap_numpy(np.array([[0.0, 1.0], [-kp, -kd]]), C)
    np.testing.assert_allclose(lyapunov_closed_loop(kp, kd, 3.0, 0.7, 2.0), [P[0, 0], P[0, 1], P[1, 1]], rtol=1e-10)


def test_design_gains_are_the_requested_bandwidth_and_damping():
    d = CostDesign(100.0, 0.8, 1.0, 0.002, 0.2)
    kp, kd = d.gains
    assert kp == pytest.approx(100.0 ** 2)
    assert kd == pytest.approx(2 * 0.8 * 100.0)


def _run_double_integrator(alpha: float, scale: float, seconds: float):
    """Player on q̈ = g u + d(t), regulation to 0; d is a multi-sine acceleration (excitation)."""
    est = JointEstimate(1, 1, 100.0, 1.2e-5, 0.0, 0.0, 0.0, 0.0, 10.0)
    p = FuzzyNzsgPlayer(est, {"learning_rate": alpha, "initial_weight_scale": scale, "tau_s_feedforward_gain": 0.0,
                              "bandwidth_rad_s": 100.0, "damping_ratio": 0.8}, 1e-3)
    g, T = est.g, 1e-3
    intent = IntentionSample(0, np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(3))
    freqs = (0.7, 1.9, 3.1, 5.3, 8.9, 13.7)
    phases = np.random.default_rng(0).uniform(0, 2 * math.pi, len(freqs))
    q = dq = 0.0
    for k in range(int(seconds / T)):
        t = k * T
        d = 10.0 * sum(math.sin(2 * math.pi * f * t + ph) for f, ph in zip(freqs, phases))
        out = p.update(JointMeasurement(k, q, dq, 0.0), intent, {})
        assert out.status == "ok"
        acc = g * out.motor_torque + d
        q += dq * T + 0.5 * acc * T * T
        dq += acc * T
    return p


def test_online_critic_converges_to_riccati_solution():
    wn, zeta = 100.0, 0.8
    Q, R = design_qr(wn, zeta)
    P = care_kleinman(Q, R, np.array([[1e4, 100.0]]))
    p = _run_double_integrator(alpha=100.0, scale=0.5, seconds=30.0)
    E, V, j0 = p.design.e_range, p.design.v_range, p.design.j0
    W = np.array(p.critic.w[:27]).reshape(9, 3)
    centre = W[4]  # rule (Zero, Zero)
    P_learned = np.array([[centre[0] * j0 / E ** 2, centre[1] * j0 / (2 * E * V)],
                          [centre[1] * j0 / (2 * E * V), centre[2] * j0 / V ** 2]])
    # started 50 % off; must be within 4 % entry-wise
    np.testing.assert_allclose(P_learned, P, rtol=0.04)
    # and the learned value function matches xᵀPx over the region the centre rule covers
    from mrm_control.fuzzy import FuzzyQuadraticBasis, dense
    for s1, s2 in np.random.default_rng(3).uniform(-0.8, 0.8, size=(50, 2)):
        idx, phi, _, _ = FuzzyQuadraticBasis.features(s1, s2)
        v = j0 * float(np.dot(p.critic.w[:27], dense(idx, phi, 27)))
        x = np.array([s1 * E, s2 * V])
        assert v == pytest.approx(x @ P @ x, rel=0.06)


def test_without_learning_the_cold_critic_stays():
    p = _run_double_integrator(alpha=0.0, scale=0.5, seconds=1.0)
    np.testing.assert_allclose(p.critic.w[:27], np.array(p.optimum[:27]) * 0.5)


def test_blended_policy_gradient_equals_exact_at_equal_rules_and_has_no_relay():
    from mrm_control.critic import Critic
    from mrm_control.fuzzy import FuzzyQuadraticBasis, quadratic_weights

    equal = Critic(FuzzyQuadraticBasis, 0, quadratic_weights(1.0, 1.25, 1.0))
    rng = np.random.default_rng(5)
    for s1, s2 in rng.uniform(-2, 2, size=(100, 2)):
        assert equal.policy_gradient(s1, s2, True) == pytest.approx(equal.policy_gradient(s1, s2, False), rel=1e-12)
    # rules differ in w1 only (the e² weight, which has no ė-gradient of its own): the exact gradient
    # jumps across s2 = 0 by ~Δw1 s1², the blended one is continuous
    w = quadratic_weights(1.0, 1.25, 1.0)
    w[3 * 0 + 0] = 3.0  # rule 0 = (Positive e, Positive ė)
    c = Critic(FuzzyQuadraticBasis, 0, w)
    s1 = 3.0
    jump_exact = c.policy_gradient(s1, 1e-9, False) - c.policy_gradient(s1, -1e-9, False)
    jump_blend = c.policy_gradient(s1, 1e-9, True) - c.policy_gradient(s1, -1e-9, True)
    assert abs(jump_exact) == pytest.approx(2.0 * s1 * s1, rel=1e-6)
    assert abs(jump_blend) < 1e-6
