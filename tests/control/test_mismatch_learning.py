"""fuzzy_nzsg on a joint whose TRUE friction differs from its model: the learned weights converge to
that plant's optimum, computed independently (numpy CARE by the Hamiltonian's stable eigenvectors)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_common.signals import IntentionSample, JointMeasurement
from mrm_control.compensator import JointEstimate
from mrm_control.critic import CostDesign
from mrm_control.mismatch_features import MISMATCH_LABELS
from mrm_control.player import FuzzyNzsgPlayer

T = 1e-3
T_NS = 1_000_000                   # T [ns] (the stamps)
G_INV = 1.2e-5 * 100.0            # I_m γ [kg·m²]
F_EST = (0.012, 0.03, 0.04, 20.0)  # f̂_b, f̂_c, f̂_s, f̂_τ (the model)
TRUE_SCALE = 1.5                   # the plant's friction is 50 % above the model


def care_hamiltonian(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """CARE solution from the stable invariant subspace of the Hamiltonian matrix (independent of the code)."""
    n = A.shape[0]
    H = np.block([[A, -B @ np.linalg.solve(R, B.T)], [-Q, -A.T]])
    w, v = np.linalg.eig(H)
    stable = v[:, w.real < 0]
    return np.real(stable[n:] @ np.linalg.inv(stable[:n]))


def run_joint(params: dict, seconds: float) -> tuple[FuzzyNzsgPlayer, list[float], list[tuple[float, float]]]:
    """One joint, rotor only, true friction TRUE_SCALE × the model; q_d = 0.1 sin(2π·0.5 t).

    Returns the player, e per cycle and per cycle (learned bias θᵀΦ, the true error acceleration d the
    plant adds to the model, ë = a₂ + d) [rad/s²]."""
    est = JointEstimate(1, 1, 100.0, 1.2e-5, *F_EST, 0.12)
    p = FuzzyNzsgPlayer(est, params, T)
    fb, fc, fs, ft = TRUE_SCALE * F_EST[0], TRUE_SCALE * F_EST[1], TRUE_SCALE * F_EST[2], F_EST[3]
    q = dq = 0.0
    prev = None
    errors = []
    bias = []
    w = math.pi
    ad = 0.0
    for k in range(int(seconds / T)):
        out = p.update(JointMeasurement(k * T_NS, q, dq, 0.0), prev, {})
        errors.append(out.extras["e"])
        fr = fb * dq + (fs * math.exp(-ft * dq * dq) + fc) * math.tanh(dq / 1e-3)
        bias.append((out.extras["bias"], (out.extras["u1"] - fr) / G_INV - ad))
        t = k * T
        ad = -0.1 * w * w * math.sin(w * t)
        prev = IntentionSample(k * T_NS, np.array([0.1 * math.sin(w * t)]), np.array([0.1 * w * math.cos(w * t)]),
                               np.array([-0.1 * w * w * math.sin(w * t)]), np.zeros(3))
        u = out.motor_torque
        for _ in range(4):
            fr = fb * dq + (fs * math.exp(-ft * dq * dq) + fc) * math.tanh(dq / 1e-3)
            dq += T / 4 * (u - fr) / G_INV
            q += T / 4 * dq
    return p, errors, bias


@pytest.mark.slow
def test_weights_converge_to_the_true_plants_optimum():
    # cold critic (0.5 × the nominal optimum) on a plant with 50 % more friction than the model
    p, errors, bias = run_joint({"initial_weight_scale": 0.5, "learning_rate": 30.0}, 15.0)
    # the optimal policy makes the realised error dynamics the design's double integrator, i.e. its bias
    # cancels the error acceleration d the true plant adds to the model: compare θᵀΦ with the true d
    # (from the plant's own friction) along the last 5 s, where |q̇_d| > 0.1 rad/s (at a reversal the
    # plant's friction switches within ~1 ms, faster than any window or the compensator's smoothed sign)
    b = np.array(bias[-5000:])
    t = (np.arange(len(errors)) - 1) * T
    moving = np.abs(0.1 * math.pi * np.cos(math.pi * t[-5000:])) > 0.1
    learned, true_d = b[moving, 0], b[moving, 1]
    rel = np.sqrt(np.mean((learned - true_d) ** 2)) / np.sqrt(np.mean(true_d ** 2))
    assert rel < 0.1, (rel, dict(zip(MISMATCH_LABELS, p.identifier.theta)))
    assert np.sqrt(np.mean(true_d ** 2)) > 10.0  # the mismatch is there: tens of rad/s²
    # the critic: its policy gains at the end against the CARE of the realised error model ë = a
    d = p.design
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    P = care_hamiltonian(A, B, np.diag([d.q_e, d.q_v]), np.array([[d.r]]))
    k_true = (B.T @ P / d.r).ravel()
    eps = 1e-3
    c = p.critic
    gain_e = p._policy_scale * (c.policy_gradient(eps, 0.0, True) - c.policy_gradient(-eps, 0.0, True)) / (2 * eps * d.e_range)
    gain_v = p._policy_scale * (c.policy_gradient(0.0, eps, True) - c.policy_gradient(0.0, -eps, True)) / (2 * eps * d.v_range)
    # (they start at 0.5 ×, i.e. 50 % off; the bias above converges much faster than the critic)
    assert abs(gain_e / k_true[0] - 1.0) < 0.1 and abs(gain_v / k_true[1] - 1.0) < 0.1, (gain_e, gain_v, k_true)
    # and learning pays: tracking over the last 5 s against the same run with learning off
    _, off, _ = run_joint({"initial_weight_scale": 1.0, "learning_rate": 0.0}, 6.0)
    rms_on = float(np.sqrt(np.mean(np.square(errors[-5000:]))))
    rms_off = float(np.sqrt(np.mean(np.square(off[-5000:]))))
    assert rms_on < 0.5 * rms_off, (rms_on, rms_off)


def test_weights_stay_put_when_the_plant_matches_the_model():
    global TRUE_SCALE
    saved, TRUE_SCALE = TRUE_SCALE, 1.0
    try:
        p, errors, bias = run_joint({}, 6.0)
    finally:
        TRUE_SCALE = saved
    # where the joint moves the learned bias stays within 5 % of the modelled breakaway acceleration
    # g (f̂_c + f̂_s) (near reversals it may absorb what the compensator's smoothed sign leaves)
    t = (np.arange(len(errors)) - 1) * T
    moving = np.abs(0.1 * math.pi * np.cos(math.pi * t)) > 0.1
    learned = np.array(bias)[moving, 0][-3000:]
    assert np.sqrt(np.mean(learned ** 2)) < 0.05 * (F_EST[1] + F_EST[2]) / G_INV, p.identifier.theta
    w0 = np.array(p.optimum)
    assert np.linalg.norm(np.array(p.critic.w) - w0) / np.linalg.norm(w0) < 0.02
