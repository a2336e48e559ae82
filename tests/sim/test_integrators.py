"""The plant's integrators and kernels: W-method conditions, convergence order, the float and
array paths against each other, and the imex plant against fine-step RK4."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_sim import integrators as itg
from mrm_sim.human import HandshakeIntention, HumanLimb
from mrm_sim.array_kernel import ArrayKernel
from mrm_sim.kernels import FloatKernel, inverse_small, solve_small
from mrm_sim.plant import Plant
from mrm_description.robot_spec import load_robot


def _stability(z: complex, w: complex) -> complex:
    """R for y' = λy, hλ = z, with the method's Jacobian hJ = w (W-method: J need not be λ)."""
    A, G, b = itg.tableau()
    k = np.zeros(4, dtype=complex)
    for i in range(4):
        k[i] = (z * (1.0 + A[i, :i] @ k[:i]) + w * (G[i, :i] @ k[:i])) / (1.0 - G[i, i] * w)
    return 1.0 + b @ k


def test_w_method_order_conditions_and_l_stability():
    A, G, b = itg.tableau()
    one, c = np.ones(4), A.sum(axis=1)
    # RK4 part (order 4) and the W conditions up to order 3 (independent of J)
    assert b @ one == pytest.approx(1.0) and b @ c == pytest.approx(0.5) and b @ c**2 == pytest.approx(1 / 3)
    assert b @ A @ c == pytest.approx(1 / 6) and b @ c**3 == pytest.approx(0.25) and b @ A @ A @ c == pytest.approx(1 / 24)
    for value in (b @ G @ one, b @ G @ c, b @ A @ G @ one, b @ G @ G @ one):
        assert abs(value) < 1e-15
    assert abs(_stability(-1e9, -1e9)) < 1e-6                               # L-stable
    assert max(abs(_stability(1j * y, 1j * y)) for y in np.logspace(-3, 4, 400)) <= 1.0 + 1e-12   # A-stable
    xs = -np.logspace(-3, 5, 400)
    assert all(_stability(x, x).real > 0.0 for x in xs)                    # no sign-flipping overshoot
    assert _stability(-3.0, -3.0).real == pytest.approx(np.exp(-3.0), abs=0.005)


def _pendulums(q, v, gu, z):
    """A nonlinear non-stiff 2-DoF test system q̈ = f(q, q̇) (no robot needed)."""
    return [-9.0 * np.sin(q[0]) + 0.5 * v[1] * v[0] + 0.3 * np.cos(q[1]), -4.0 * np.sin(q[1] - q[0]) - 0.2 * v[1]]


def _integrate(period, h, steps, M0, D0, a_fn=_pendulums):
    q, v = [0.8, -0.4], [0.3, 1.1]
    for _ in range(steps):
        start = (M0, D0, None)
        q, v = period(a_fn, q, v, None, a_fn(q, v, None, None), h, 1, [None] * 3, start)
    return np.array(q + v)


@pytest.mark.parametrize("D0,order", [([0.0, 0.0], 4), ([40.0, 7.0], 3)])
def test_convergence_order_for_any_jacobian(D0, order):
    """The W-method converges with order 3 for an arbitrary (here: wrong) J, order 4 with J = 0."""
    M0 = [[1.0, 0.2], [0.2, 0.5]]
    ref = _integrate(itg.rk4_float, 1e-3 / 8, 8 * 400, M0, D0)
    err = [np.abs(_integrate(itg.imex_float2, 0.4 / n, n, M0, D0) - ref).max() for n in (50, 100, 200)]
    rates = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(rates > order - 0.3), (err, rates)


def test_float_array_and_two_joint_imex_agree():
    M0, D0 = [[1.0, 0.2], [0.2, 0.5]], [40.0, 7.0]
    a_arr = lambda q, v, gu, z: np.array(_pendulums(q, v, gu, z))  # noqa: E731
    at = lambda q, v, gu, z: (_pendulums(q, v, gu, z), M0, D0)  # noqa: E731
    at_arr = lambda q, v, gu, z: (a_arr(q, v, gu, z), np.array(M0), np.array(D0))  # noqa: E731
    q, v = [0.8, -0.4], [0.3, 1.1]
    a1 = _pendulums(q, v, None, None)
    f2 = itg.imex_float2(_pendulums, q, v, None, a1, 1e-3, 3, [None] * 7, (M0, D0, at))
    fl = itg.imex_float(_pendulums, q, v, None, a1, 1e-3, 3, [None] * 7, (M0, D0, at))
    ar = itg.imex_array(a_arr, np.array(q), np.array(v), None, np.array(a1), 1e-3, 3, [None] * 7,
                        (np.array(M0), np.array(D0), at_arr))
    assert np.allclose(np.concatenate(f2), np.concatenate(fl), rtol=0, atol=1e-15)
    assert np.allclose(np.concatenate(f2), np.concatenate(ar), rtol=0, atol=1e-14)


def test_three_joint_imex_agrees_with_the_generic_one():
    rng = np.random.default_rng(5)
    X = rng.normal(size=(3, 3))
    M0, D0 = (X @ X.T + np.eye(3)).tolist(), [3000.0, 0.0, 400.0]   # stiff: the W correction matters
    f = lambda q, v, gu, z: [-np.sin(q[0]) + v[1] * v[2], -2.0 * q[1] + 0.1 * v[0], np.cos(q[2] + q[0]) - v[2]]  # noqa: E731
    at = lambda q, v, gu, z: (f(q, v, gu, z), M0, D0)  # noqa: E731
    q, v = [0.3, -0.2, 1.0], [0.5, 0.1, -0.7]
    args = (q, v, None, f(q, v, None, None), 1e-3, 2, [None] * 5, (M0, D0, at))
    a, b = itg.imex_float3(f, *args), itg.imex_float(f, *args)
    assert np.allclose(np.concatenate(a), np.concatenate(b), rtol=0, atol=1e-15)
    assert not np.allclose(np.concatenate(a), np.concatenate(itg.rk4_float(f, *args)), rtol=0, atol=1e-9)


def test_small_linear_algebra():
    rng = np.random.default_rng(3)
    for n in (1, 2, 3):
        X = rng.normal(size=(n, n))
        M = X @ X.T + n * np.eye(n)
        b = rng.normal(size=n)
        assert np.allclose(solve_small(M.tolist(), b.tolist()), np.linalg.solve(M, b), atol=1e-13)
        assert np.allclose(inverse_small(M.tolist()), np.linalg.inv(M), atol=1e-13)


@pytest.mark.parametrize("name", ["planar2", "chain3"])
def test_float_and_array_kernels_agree(name):
    p = Plant(load_robot(name), human=None)
    human = HumanLimb([20.0, 15.0, 10.0], [300.0, 200.0, 100.0], HandshakeIntention(np.zeros(3), [0, 0.03, 0]))
    n = p.n
    fk = FloatKernel(p.model, p._friction_out, human.stiffness, human.damping)
    ak = ArrayKernel(p.model, p._friction_out, human.stiffness, human.damping)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, dq, gu = rng.uniform(-1, 1, n), rng.uniform(-0.05, 0.05, n), rng.uniform(-3, 3, n)
        z_hd = rng.uniform(-0.3, 0.3, 3)
        a_f = fk.accel(q.tolist(), dq.tolist(), gu.tolist(), z_hd.tolist())
        a_a = ak.accel(q, dq, gu, z_hd)
        f_ext = human.force_at(z_hd, p.model.handle_position(q), p.model.handle_velocity(q, dq))
        a_ref = p.model.forward_dynamics(q, dq, gu / p.gamma, f_ext, p.friction(q, dq))
        assert np.allclose(a_f, a_ref, rtol=1e-10, atol=1e-10) and np.allclose(a_a, a_ref, rtol=1e-10, atol=1e-10)
        tf, ta = fk.truth_terms(q, dq, gu, z_hd.tolist(), True), ak.truth_terms(q, dq, gu, z_hd, True)
        for x, y in zip(tf, ta):
            assert np.allclose(np.asarray(x, dtype=float), y, rtol=1e-10, atol=1e-12)
        # the slope is the derivative of the friction (central difference), clipped at 0
        e = 1e-7
        fd = (ak.friction(q, dq + e) - ak.friction(q, dq - e)) / (2 * e)
        assert np.allclose(ta[2], np.maximum(fd, 0.0), rtol=1e-5, atol=1e-6)


def _tracking_run(integrator, substeps, width=None):
    """PD tracking of a 0.3 rad, 1 Hz sine through zero velocity (friction sign flips), with a human."""
    spec = load_robot("planar2")
    z0 = Plant(spec, human=None).model.handle_position(spec.home_q)
    human = HumanLimb([20.0] * 3, [300.0] * 3, HandshakeIntention(z0, [0.0, 0.03, 0.0], 1.0, rng=2, ramp_s=0.2))
    kw = {} if width is None else {"friction_sign_width": width}   # the same friction law for every run
    p = Plant(spec, human=human, sensor_noise=False, integrator=integrator, substeps=substeps, **kw)
    out = []
    for k in range(1500):
        js, _ = p.measure(k)
        t = k * 1e-3
        qr, dqr = spec.home_q + 0.3 * np.sin(2 * np.pi * t), 0.6 * np.pi * np.cos(2 * np.pi * t)
        p.step(p.model.gravity(js.position) + 300.0 * (qr - js.position) + 10.0 * (dqr - js.velocity))
        out.append(np.concatenate([p.truth.q, p.truth.tau_s]))
    return np.array(out), p


def test_imex_at_one_step_per_period_tracks_fine_rk4():
    """imex, h = 1 ms vs RK4 at h = T/16 with the same friction width: differences far below the
    sensors' resolution; RK4 at h = 1 ms would need twice the width (or be unstable)."""
    p = Plant(load_robot("planar2"), human=None)                  # the default: imex, 1 substep
    assert p.integrator == "imex" and p.h == pytest.approx(1e-3)
    # the width RK4 needs at h = T/2 (the former default), and narrow
    assert np.array_equal(p.friction.width, Plant(p.spec, human=None, substeps=2, integrator="rk4").friction.width)
    w = float(p.friction.width.max())
    assert w <= 0.02
    ref, _ = _tracking_run("rk4", 16, width=w)
    imex, _ = _tracking_run("imex", 1, width=w)
    rms = np.sqrt(np.mean((imex - ref) ** 2, axis=0))
    assert np.abs(ref[:, :2] - ref[0, :2]).max() > 0.25                      # it really moved
    assert np.all(rms[:2] < 1e-4) and np.all(rms[2:] < 0.015), rms           # q [rad], τ_s [N·m]
