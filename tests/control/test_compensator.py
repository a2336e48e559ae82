"""Compensator eq. (24): with exact estimates and no noise it cancels the joint model of eq. (1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_common.signals import IntentionSample, JointMeasurement, PlayerState
from mrm_control.compensator import Compensator, JointEstimate, friction_estimate
from mrm_control.pd import PdCompPlayer

I_M, GAMMA = 1.2e-5, 100.0
FB, FC, FS, FT = 0.012, 0.030, 0.040, 20.0
EPS = 0.01  # smoothed-sign width used by both the compensator and this test's plant


def plant_friction(dq: float) -> float:
    """Eq. (2) written out independently (smoothed sign, no ripple)."""
    return FB * dq + (FS * math.exp(-FT * dq * dq) + FC) * math.tanh(dq / EPS)


def plant_acceleration(u: float, dq: float, tau_s: float, coupling: float) -> float:
    """Eq. (1) solved for q̈: I_m γ q̈ = u − τ_s/γ − f_r(q̇) − I_c."""
    return (u - tau_s / GAMMA - plant_friction(dq) - coupling) / (I_M * GAMMA)


def estimate(i: int, n: int, **kw) -> JointEstimate:
    base = dict(joint_index=i, n_joints=n, gear_ratio=GAMMA, rotor_inertia=I_M, friction_viscous=FB,
                friction_coulomb=FC, friction_static=FS, friction_stribeck=FT, motor_torque_limit=1.0)
    base.update(kw)
    return JointEstimate(**base)


def test_friction_estimate_is_eq2():
    est = estimate(1, 1)
    for v in np.linspace(-0.5, 0.5, 41):
        assert friction_estimate(est, v, EPS) == pytest.approx(plant_friction(v), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_exact_compensation_makes_the_joint_follow_the_desired_acceleration(seed):
    """On the desired trajectory (q̇ = q̇_d), u = u1 gives q̈ = q̈_d exactly, incl. the coupling I_m q̈_1."""
    rng = np.random.default_rng(seed)
    est = estimate(2, 2, coupling_d={1: 0.8}, coupling_theta={})
    comp = Compensator(est, 1e-3, sign_velocity=EPS, tau_s_gain=1.0, tau_s_filter_hz=0.0, coupling=True)
    for _ in range(50):
        vd, ad = rng.uniform(-1, 1), rng.uniform(-20, 20)
        tau_s = rng.uniform(-4, 4)
        acc1 = rng.uniform(-30, 30)
        nb = {1: PlayerState(0, 1, 0.0, 0.0, acc1, 0.0)}
        u1 = comp(vd, ad, tau_s, nb)
        coupling = I_M * 0.8 * acc1
        assert plant_acceleration(u1, vd, tau_s, coupling) == pytest.approx(ad, rel=1e-9, abs=1e-9)
        # leaving out any one term breaks it
        comp.coupling = False
        assert abs(plant_acceleration(comp(vd, ad, tau_s, nb), vd, tau_s, coupling) - ad) > 1e-3 * abs(acc1)
        comp.coupling = True


def test_theta_coupling_uses_neighbour_velocities():
    est = estimate(3, 3, coupling_d={}, coupling_theta={(1, 2): -0.6})
    comp = Compensator(est, 1e-3, EPS, 0.0, 0.0, True)
    nb = {1: PlayerState(0, 1, 0.0, 2.0, 0.0, 0.0), 2: PlayerState(0, 2, 0.0, -1.5, 0.0, 0.0)}
    assert comp.coupling_estimate(nb) == pytest.approx(I_M * -0.6 * 2.0 * -1.5)
    assert comp.coupling_estimate({1: nb[1]}) == 0.0  # a missing neighbour contributes nothing


def test_pd_comp_tracks_with_exact_model_and_no_noise():
    """Closed loop: exact estimates, exogenous τ_s measured without delay → error stays at integration level."""
    est = estimate(1, 1, motor_torque_limit=10.0)
    player = PdCompPlayer(est, {"friction_sign_velocity_rad_s": EPS}, 1e-3)
    T, sub = 1e-3, 20
    q = 0.0
    dq = 2 * math.pi * 0.2  # start on the trajectory q_d = 0.2 sin(2π t)
    prev = None
    worst = 0.0
    for k in range(3000):
        t = k * T
        w = 2 * math.pi
        tau_s = 3.0 * math.sin(3.0 * t)
        out = player.update(JointMeasurement(k, q, dq, tau_s), prev, {})
        tn = t + T  # the intention the player will use next cycle is the one for t_k (cycle delay)
        prev = IntentionSample(k, np.array([0.2 * math.sin(w * tn)]), np.array([0.2 * w * math.cos(w * tn)]),
                               np.array([-0.2 * w * w * math.sin(w * tn)]), np.zeros(3))
        h = T / sub
        for j in range(sub):
            ts = t + j * h
            acc = plant_acceleration(out.motor_torque, dq, 3.0 * math.sin(3.0 * ts), 0.0)
            q += dq * h + 0.5 * acc * h * h
            dq += acc * h
        if k > 100:
            worst = max(worst, abs(q - 0.2 * math.sin(w * (t + T))))
    assert worst < 2e-4  # rad (PD alone at the same gains: several mrad, see test_player)
