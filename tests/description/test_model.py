"""RobotModel against independent references: hand-derived 2-link equations, the
axes of eq. (4), link-side Newton–Euler for τ_s, static holding torques and the power balance."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot

from description_helpers import own_D_Theta, own_fk


# ----------------------------------------------------------------- analytic 2-link
def planar2_params(spec):
    m1, m2 = spec.modules
    return dict(m1=m1.mass, m2=m2.mass, c1=m1.com[0], c2=m2.com[0], I1=m1.inertia[2, 2], I2=m2.inertia[2, 2],
                l1=m2.origin_xyz[0], l2=spec.handle_xyz[0], Im=m1.rotor_inertia, g=m1.gear_ratio)


def analytic_2link(P, q, dq, grav_y=0.0):
    """M, h of the planar 2-link arm with its two rotors, from the Lagrangian by hand.

    Rotor 1 (on the base) spins at γ q̇1; rotor 2 rides on link 1 and spins at q̇1 + γ q̇2
    (its axis is parallel to joint 1's), so T_r = ½ I_m (γ q̇1)² + ½ I_m (q̇1 + γ q̇2)².
    Gravity ``grav_y`` [m/s²] along −y of base_link (0 for the horizontal platform).
    """
    m1, m2, c1, c2, I1, I2, l1, Im, g = (P[k] for k in ("m1", "m2", "c1", "c2", "I1", "I2", "l1", "Im", "g"))
    c, s = np.cos(q[1]), np.sin(q[1])
    M11 = I1 + m1 * c1**2 + I2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * c) + Im * g**2 + Im
    M12 = I2 + m2 * (c2**2 + l1 * c2 * c) + Im * g
    M22 = I2 + m2 * c2**2 + Im * g**2
    hc = m2 * l1 * c2 * s
    h = np.array([-hc * (2 * dq[0] * dq[1] + dq[1] ** 2), hc * dq[0] ** 2])
    G = grav_y * np.array([(m1 * c1 + m2 * l1) * np.cos(q[0]) + m2 * c2 * np.cos(q[0] + q[1]),
                           m2 * c2 * np.cos(q[0] + q[1])])
    return np.array([[M11, M12], [M12, M22]]), h + G


def analytic_jacobian(P, q):
    l1, l2 = P["l1"], P["l2"]
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12], [0.0, 0.0]])


def test_planar2_equals_analytic_2link_equations():
    spec = load_robot("planar2")
    model, P = RobotModel(spec), planar2_params(spec)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, dq = rng.uniform(-2.5, 2.5, 2), rng.uniform(-3, 3, 2)
        M, h = analytic_2link(P, q, dq)
        assert np.allclose(model.mass_matrix(q), M, rtol=1e-12, atol=1e-15)
        assert np.allclose(model.bias(q, dq), h, rtol=1e-10, atol=1e-13)
        assert np.allclose(model.handle_jacobian(q), analytic_jacobian(P, q), atol=1e-14)
        u, f = rng.normal(0, 0.05, 2), rng.normal(0, 2, 3)
        ddq = model.forward_dynamics(q, dq, u, f_ext=f)
        rhs = P["g"] * u + analytic_jacobian(P, q).T @ f - h
        assert np.allclose(M @ ddq, rhs, rtol=1e-10, atol=1e-12)


def test_planar2_in_a_vertical_plane_has_the_analytic_gravity(variant):
    spec = variant("planar2", lambda d: d.update(gravity=[0.0, -9.81, 0.0]))
    model, P = RobotModel(spec), planar2_params(spec)
    rng = np.random.default_rng(8)
    for _ in range(10):
        q, dq = rng.uniform(-2.5, 2.5, 2), rng.uniform(-3, 3, 2)
        M, h = analytic_2link(P, q, dq, grav_y=9.81)
        assert np.allclose(model.bias(q, dq), h, rtol=1e-10, atol=1e-12)
        assert np.allclose(model.gravity(q), analytic_2link(P, q, 0 * dq, 9.81)[1], rtol=1e-12)


def test_parallel_axes_give_D_one_and_Theta_zero():
    model = RobotModel(load_robot("planar2"))
    q = np.array([0.3, -1.1])
    assert np.allclose(model.coupling_D(q), [[0, 0], [1, 0]])
    assert np.allclose(model.coupling_Theta(q), 0)


# ---------------------------------------------------------------- eq. (4) coupling
def _only_rotor(variant, keep: int | None):
    def edit(d):
        for i, m in enumerate(d["modules"]):
            if i != keep:
                m["actuator"]["rotor_inertia"] = 0.0
    return RobotModel(variant("chain3", edit))


def test_chain3_axes_are_not_trivial_and_coupling_matches_the_axes():
    spec = load_robot("chain3")
    model = RobotModel(spec)
    q = np.array([0.4, 0.9, 0.3])
    D, T = own_D_Theta(spec, q)
    assert np.allclose(model.coupling_D(q), D, atol=1e-14)
    assert np.allclose(model.coupling_Theta(q), T, atol=1e-14)
    off = D[np.tril_indices(3, -1)]
    assert np.all(np.abs(off) > 0.1) and np.all(np.abs(off) < 0.99)
    assert abs(T[2, 0, 1]) > 0.1


@pytest.mark.parametrize("i", [0, 1, 2])
def test_chain3_rotor_part_of_M_and_bias_equals_Im_D_and_Im_Theta(variant, i):
    spec = load_robot("chain3")
    Im, g = spec.modules[i].rotor_inertia, spec.modules[i].gear_ratio
    with_rotor, without = _only_rotor(variant, i), _only_rotor(variant, None)
    rng = np.random.default_rng(11 + i)
    for _ in range(5):
        q, dq = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        D, T = own_D_Theta(spec, q)
        dM = with_rotor.mass_matrix(q) - without.mass_matrix(q)
        expected_row = np.zeros(3)
        expected_row[:i] = g * Im * D[i, :i]
        expected_row[i] = g * g * Im
        assert np.allclose(dM[i], expected_row, rtol=1e-9, atol=1e-15)
        # the carrier part: ½ I_m (Σ_j D_ij q̇_j)² couples only the joints below i
        assert np.allclose(dM[:i, :i], Im * np.outer(D[i, :i], D[i, :i]), atol=1e-15)
        dh = with_rotor.bias(q, dq) - without.bias(q, dq)
        theta_term = sum(T[i, k, j] * dq[k] * dq[j] for j in range(i) for k in range(j))
        assert dh[i] == pytest.approx(g * Im * theta_term, rel=1e-8, abs=1e-15)


def test_rotor_torque_is_eq1_with_eq4_coupling():
    spec = load_robot("chain3")
    model = RobotModel(spec)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, dq, ddq = (rng.uniform(-2, 2, 3) for _ in range(3))
        D, T = own_D_Theta(spec, q)
        Im, g = spec.rotor_inertias, spec.gear_ratios
        Ic = Im * (D @ ddq + np.einsum("ikj,k,j->i", T, dq, dq))
        assert np.allclose(model.rotor_torque(q, dq, ddq), Im * g * ddq + Ic, rtol=1e-9, atol=1e-14)


# ------------------------------------------------------------ joint torque sensor
def _link_side_tau_s(spec, model, q, dq, ddq, f):
    """τ_s from link-side Newton–Euler: Pinocchio rnea on the link-only model (gravity, human
    force at tool0) plus the moments the rotors riding on each subtree need, v_li·dH_l/dt,
    with H_l = I_m v_ml (v_ml·ω_carrier + γ q̇_l) differentiated numerically in time."""
    lm, ld = model.link_model, model.link_data
    pin.framesForwardKinematics(lm, ld, q)
    n = spec.n
    fext = [pin.Force.Zero() for _ in range(lm.njoints)]
    Rn, pn = ld.oMi[n].rotation, ld.oMi[n].translation
    p_tool = ld.oMf[lm.getFrameId("tool0")].translation
    fext[n] = pin.Force(Rn.T @ f, Rn.T @ np.cross(p_tool - pn, f))
    tau = pin.rnea(lm, ld, q, dq, ddq, fext).copy()

    def H(t):
        qt, vt = q + dq * t + 0.5 * ddq * t * t, dq + ddq * t
        fk, _ = own_fk(spec, qt)
        out = []
        for l in range(n):
            w_carrier = sum((fk[k][1] * vt[k] for k in range(l)), np.zeros(3))
            v_m = fk[l][2]
            out.append(spec.modules[l].rotor_inertia * v_m * (v_m @ w_carrier + spec.modules[l].gear_ratio * vt[l]))
        return np.array(out)

    dt = 1e-5
    dH = (H(dt) - H(-dt)) / (2 * dt)
    fk, _ = own_fk(spec, q)
    for i in range(n):
        tau[i] += sum(fk[i][1] @ dH[l] for l in range(i + 1, n))
    return tau


@pytest.mark.parametrize("name", ["planar2", "chain3"])
def test_sensor_torque_equals_link_side_newton_euler(name):
    spec = load_robot(name)
    model = RobotModel(spec)
    rng = np.random.default_rng(21)
    for _ in range(4):
        q, dq = rng.uniform(-2, 2, spec.n), rng.uniform(-1.5, 1.5, spec.n)
        u, fr, f = rng.normal(0, 0.05, spec.n), rng.normal(0, 0.02, spec.n), rng.normal(0, 3, 3)
        ddq = model.forward_dynamics(q, dq, u, f_ext=f, friction_motor=fr)
        tau_s = model.sensor_torque(q, dq, ddq, u, fr)
        ref = _link_side_tau_s(spec, model, q, dq, ddq, f)
        assert np.allclose(tau_s, ref, rtol=1e-6, atol=1e-7), (tau_s, ref)


def test_static_holding_torque_chain3():
    spec = load_robot("chain3")
    model = RobotModel(spec)
    q = np.array([0.5, 0.8, -0.6])
    f = np.array([1.0, -2.0, 3.0])
    fk, p_tool = own_fk(spec, q)
    g = spec.gravity
    # holding torque by hand: minus the moments of gravity and of f about each axis
    hold = np.zeros(3)
    for i in range(3):
        p_i, v_i = fk[i][0], fk[i][1]
        moment = sum(np.cross(fk[b][0] + fk[b][3] @ spec.modules[b].com - p_i, spec.modules[b].mass * g) for b in range(i, 3))
        moment = moment + np.cross(p_tool - p_i, f)
        hold[i] = -v_i @ moment
    assert np.allclose(model.gravity(q) - model.handle_jacobian(q).T @ f, hold, atol=1e-12)
    u = hold / spec.gear_ratios
    ddq = model.forward_dynamics(q, np.zeros(3), u, f_ext=f)
    assert np.allclose(ddq, 0.0, atol=1e-10)
    assert np.allclose(model.sensor_torque(q, np.zeros(3), ddq, u), hold, atol=1e-9)
    assert abs(model.gravity(q)[1]) > 1.0  # gravity really loads the shoulder


# ------------------------------------------------------------ energy and kinematics
@pytest.mark.parametrize("name", ["planar2", "chain3", "chain7"])
def test_power_balance(name):
    """dE/dt = q̇ᵀ(γ(u − f_r) + J_zᵀ f) along the motion: M, h and V belong to one Lagrangian."""
    spec = load_robot(name)
    model = RobotModel(spec)
    rng = np.random.default_rng(4)
    for _ in range(3):
        q, dq = rng.uniform(-2, 2, spec.n), rng.uniform(-1, 1, spec.n)
        u, fr, f = rng.normal(0, 0.05, spec.n), rng.normal(0, 0.02, spec.n), rng.normal(0, 3, 3)
        ddq = model.forward_dynamics(q, dq, u, f, fr)
        dt = 1e-6
        E = [model.energy(q + s * dt * dq + 0.5 * (s * dt) ** 2 * ddq, dq + s * dt * ddq) for s in (-1, 1)]
        dEdt = (E[1] - E[0]) / (2 * dt)
        power = dq @ (spec.gear_ratios * (u - fr) + model.handle_jacobian(q).T @ f)
        assert dEdt == pytest.approx(power, rel=1e-5, abs=1e-8)


@pytest.mark.parametrize("name", ["chain3", "chain7"])
def test_handle_kinematics(name):
    spec = load_robot(name)
    model = RobotModel(spec)
    q = np.linspace(-0.8, 0.9, spec.n)
    _, p_tool = own_fk(spec, q)
    assert np.allclose(model.handle_position(q), p_tool, atol=1e-14)
    eps = 1e-7
    J_fd = np.column_stack([(model.handle_position(q + eps * e) - model.handle_position(q - eps * e)) / (2 * eps)
                            for e in np.eye(spec.n)])
    assert np.allclose(model.handle_jacobian(q), J_fd, atol=1e-8)


@pytest.mark.parametrize("name", ["planar2", "chain3", "chain7"])
def test_mimic_hot_path_equals_the_explicit_projection(name):
    model = RobotModel(load_robot(name))
    rng = np.random.default_rng(9)
    for _ in range(5):
        q, dq = rng.uniform(-2, 2, model.n), rng.uniform(-2, 2, model.n)
        M, h, z, J = model.terms(q, dq)
        assert np.allclose(M, model.mass_matrix(q), atol=1e-14)
        assert np.allclose(h, model.bias(q, dq), atol=1e-12)
        assert np.allclose(z, model.handle_position(q), atol=1e-15)
        assert np.allclose(J, model.handle_jacobian(q), atol=1e-15)
        assert np.allclose(model.rotor_mass_matrix(q), M - model.link_mass_matrix(q), atol=1e-15)


# ------------------------------------------------------------------ random chains
def _random_chain(seed: int, n: int = 4):
    from mrm_description.robot_spec import robot_from_dict

    rng = np.random.default_rng(seed)

    def unit():
        v = rng.normal(size=3)
        return (v / np.linalg.norm(v)).tolist()

    modules = []
    for i in range(n):
        a, b, c = rng.uniform(0.02, 0.2, 3)           # box dimensions → a physical inertia
        m = float(rng.uniform(0.2, 2.0))
        inertia = [m * (b * b + c * c) / 12, 0.0, 0.0, m * (a * a + c * c) / 12, 0.0, m * (a * a + b * b) / 12]
        modules.append({
            "joint": {"axis": unit(), "origin": {"xyz": rng.uniform(-0.2, 0.2, 3).tolist(),
                                                 "rpy": rng.uniform(-3, 3, 3).tolist()},
                      "limits": {"effort": 20.0, "velocity": 3.0, "lower": -3.0, "upper": 3.0}},
            "link": {"mass": m, "com": rng.uniform(-0.1, 0.1, 3).tolist(), "inertia": inertia},
            "actuator": {"rotor_inertia": float(rng.uniform(5e-6, 5e-5)), "gear_ratio": float(rng.uniform(50, 160)),
                         "rotor_axis": unit() if i % 2 else None},
            "friction": {"viscous": 0.01, "coulomb": 0.03, "static": 0.04, "stribeck": 20.0},
        })
    return robot_from_dict({"name": f"random{seed}", "gravity": rng.normal(0, 5, 3).tolist(),
                            "home_q": [0.0] * n, "handle": {"xyz": rng.uniform(-0.1, 0.1, 3).tolist()},
                            "modules": modules})


@pytest.mark.parametrize("seed", range(4))
def test_random_chains_with_skewed_rotor_axes(seed):
    """Arbitrary axes, origins, inertias and rotor axes ≠ joint axes: the same identities hold."""
    spec = _random_chain(seed)
    model = RobotModel(spec)
    rng = np.random.default_rng(100 + seed)
    q, dq = rng.uniform(-2, 2, spec.n), rng.uniform(-1, 1, spec.n)
    u, fr, f = rng.normal(0, 0.05, spec.n), rng.normal(0, 0.02, spec.n), rng.normal(0, 3, 3)
    ddq = model.forward_dynamics(q, dq, u, f, fr)
    # eq. (1) rotor balance with eq. (4) built from the (skewed) rotor axes
    D, T = own_D_Theta(spec, q)
    Im, g = spec.rotor_inertias, spec.gear_ratios
    Ic = Im * (D @ ddq + np.einsum("ikj,k,j->i", T, dq, dq))
    assert np.allclose(model.rotor_torque(q, dq, ddq), Im * g * ddq + Ic, rtol=1e-8, atol=1e-13)
    # τ_s against link-side Newton–Euler
    tau_s = model.sensor_torque(q, dq, ddq, u, fr)
    assert np.allclose(tau_s, _link_side_tau_s(spec, model, q, dq, ddq, f), rtol=1e-6, atol=1e-7)
    # power balance and the two constructions (S projection, mimic joints)
    dt = 1e-6
    E = [model.energy(q + s * dt * dq + 0.5 * (s * dt) ** 2 * ddq, dq + s * dt * ddq) for s in (-1, 1)]
    power = dq @ (g * (u - fr) + model.handle_jacobian(q).T @ f)
    assert (E[1] - E[0]) / (2 * dt) == pytest.approx(power, rel=1e-5, abs=1e-8)
    M, h, _, _ = model.terms(q, dq)
    assert np.allclose(M, model.mass_matrix(q), atol=1e-14) and np.allclose(h, model.bias(q, dq), atol=1e-12)
