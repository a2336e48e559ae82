"""Encoder quantisation, filtered velocity, τ_s noise and delay, force noise, DBC quantisation."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common import can_scaling
from mrm_sim.sensors import ForceSensor, JointSensors

T = 1e-3


def make(noise=True, dbc=False, res=1e-4, delay=1, std=0.01, cutoff=100.0, seed=0):
    return JointSensors([res, res], [cutoff, cutoff], [std, std], [delay, delay], T,
                        np.random.default_rng(seed), noise=noise, dbc_quantisation=dbc)


def test_encoder_quantisation_step():
    s = make(noise=False, res=1e-4)
    q = np.linspace(-0.01, 0.01, 1001)
    readings = np.array([s.quantise_position(np.array([x, x]))[0] for x in q])
    steps = np.unique(np.round(np.diff(np.unique(readings)), 12))
    assert steps.tolist() == [1e-4]
    assert np.max(np.abs(readings - q)) <= 0.5e-4 + 1e-15


def test_velocity_is_filtered_difference_of_quantised_positions():
    s = make(noise=False, res=1e-5, cutoff=50.0)
    s.reset(np.zeros(2), np.zeros(2))
    v_true = 0.37
    for k in range(1, 400):
        _, v, _ = s.sample(np.array([v_true * k * T, -v_true * k * T]), np.zeros(2))
    # after 20 time constants the filter output equals the true rate to within one count per period
    assert v[0] == pytest.approx(v_true, abs=1e-5 / T)
    assert v[1] == pytest.approx(-v_true, abs=1e-5 / T)
    # first-order response: after exactly one sample from rest the output is α·(Δq_m/T)
    s.reset(np.zeros(2), np.zeros(2))
    _, v1, _ = s.sample(np.array([0.001, 0.0]), np.zeros(2))
    alpha = 1 - np.exp(-2 * np.pi * 50.0 * T)
    assert v1[0] == pytest.approx(alpha * 0.001 / T)


def test_torque_delay_is_exactly_one_period():
    s = make(noise=True, std=0.0, delay=1)
    s.reset(np.zeros(2), np.array([-5.0, -6.0]))
    seq = [np.array([k, 10.0 * k]) for k in range(1, 8)]
    out = [s.sample(np.zeros(2), tau)[2] for tau in seq]
    assert out[0].tolist() == [-5.0, -6.0]               # the history before the first tick
    for k in range(1, 7):
        assert out[k].tolist() == seq[k - 1].tolist()


def test_delay_per_joint_and_zero_delay():
    s = JointSensors([0, 0], [100, 100], [0, 0], [0, 3], T, np.random.default_rng(0))
    s.reset(np.zeros(2), np.zeros(2))
    out = [s.sample(np.zeros(2), np.array([k, k]))[2] for k in range(1, 10)]
    assert [o[0] for o in out] == list(range(1, 10))
    assert [o[1] for o in out] == [0, 0, 0] + list(range(1, 7))


def test_noise_std_and_seeded_reproducibility():
    std = 0.01
    a, b, c = make(std=std, seed=4), make(std=std, seed=4), make(std=std, seed=5)
    for s in (a, b, c):
        s.reset(np.zeros(2), np.zeros(2))
    xa = np.array([a.sample(np.zeros(2), np.zeros(2))[2] for _ in range(20000)])
    xb = np.array([b.sample(np.zeros(2), np.zeros(2))[2] for _ in range(20000)])
    xc = np.array([c.sample(np.zeros(2), np.zeros(2))[2] for _ in range(20000)])
    assert np.array_equal(xa, xb) and not np.array_equal(xa, xc)
    assert np.std(xa[1:], axis=0) == pytest.approx([std, std], rel=0.03)
    assert abs(np.mean(xa[1:])) < 4 * std / np.sqrt(20000)
    # the two joints' noises are independent
    assert abs(np.corrcoef(xa[1:, 0], xa[1:, 1])[0, 1]) < 0.03


def test_noise_off_means_no_noise_and_no_delay():
    s = make(noise=False, std=0.5, delay=2)
    s.reset(np.zeros(2), np.zeros(2))
    assert s.sample(np.zeros(2), np.array([1.5, -2.5]))[2].tolist() == [1.5, -2.5]


def test_force_sensor_noise():
    fs = ForceSensor(0.02, np.random.default_rng(1))
    x = np.array([fs.sample(np.array([1.0, 2.0, 3.0])) for _ in range(20000)])
    assert np.mean(x, axis=0) == pytest.approx([1, 2, 3], abs=4 * 0.02 / np.sqrt(20000))
    assert np.std(x, axis=0) == pytest.approx([0.02] * 3, rel=0.03)
    assert ForceSensor(0.02, np.random.default_rng(1), noise=False).sample(np.ones(3)).tolist() == [1, 1, 1]


def test_dbc_quantisation_matches_can_resolutions():
    s = make(noise=False, res=0.0, dbc=True)
    s.reset(np.zeros(2), np.zeros(2))
    q, v, tau = s.sample(np.array([0.1234567891, -0.5]), np.array([1.23456, 99.0]))
    for x, (res, lo, hi) in ((q, can_scaling.POSITION), (v, can_scaling.VELOCITY), (tau, can_scaling.JOINT_TORQUE)):
        assert np.allclose(np.round(x / res) * res, x, atol=1e-12)
        assert np.all((x >= lo) & (x <= hi))
    assert q[0] == pytest.approx(0.123457, abs=1e-12)
    assert tau[1] == pytest.approx(can_scaling.JOINT_TORQUE[2])     # clipped to the signal range
    f = ForceSensor(0.0, np.random.default_rng(0), dbc_quantisation=True).sample(np.array([0.12345, 0, 0]))
    assert f[0] == pytest.approx(0.123)
