"""Intention estimator (eqs. 8-11, residual form): closed loop against a human model, bad input, parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_common.errors import ParameterError
from mrm_common.signals import JointStateSample, WrenchSample
from mrm_control.ik import Planar2Link
from mrm_control.intention import PARAMS, IntentionEstimator

T = 1e-3
ARM = Planar2Link(0.28, 0.25)
Q0 = np.array([0.3, 1.2])


def closed_loop(params: dict | None, target, seconds: float, c_h: float = 20.0, g_h: float = 300.0,
                noise_n: float = 0.0, seed: int = 0):
    """A joint-space PD robot (ω_n = 100 rad/s, reflected inertia 0.12 kg·m²) tracking q̂, q̂̇, q̂̈ from
    the previous cycle, pushed by a human f = G_H(z_Hd − z) − C_H ż (eq. 7) on the handle.

    ``target(t)`` gives z_Hd. Returns per-step arrays of |f|, z_Hd, ẑ_Hd, z and the estimator.
    """
    rng = np.random.default_rng(seed)
    est = IntentionEstimator(ARM, params, T, initial_position=Q0)
    q, dq = Q0.copy(), np.zeros(2)
    kp, kd, inertia = 100.0**2, 2 * 0.8 * 100.0, 0.12
    intent = None
    log = {"f": [], "z_hd": [], "z_hat": [], "z": []}
    for k in range(int(seconds / T)):
        z_hd = np.asarray(target(k * T), dtype=float)
        jac = np.array(ARM.jacobian(q))
        z = np.array(ARM.position(q))
        f = g_h * (z_hd - z) - c_h * (jac @ dq)
        f_meas = f + noise_n * rng.standard_normal(3)
        out = est.update(JointStateSample(k * 1_000_000, q.copy(), dq.copy(), np.zeros(2)),
                         WrenchSample(k * 1_000_000, f_meas))
        assert out.stamp_ns == k * 1_000_000
        ref = intent or out
        ddq = kp * (ref.position - q) + kd * (ref.velocity - dq) + ref.acceleration + jac.T @ f / inertia
        intent = out
        dq = dq + T * ddq
        q = q + T * dq
        for key, val in (("f", np.linalg.norm(f)), ("z_hd", z_hd), ("z_hat", out.cartesian), ("z", z)):
            log[key].append(val)
    return {k: np.array(v) for k, v in log.items()}, est


@pytest.mark.parametrize("human", [(20.0, 300.0), (35.0, 800.0)], ids=["nominal", "stiff"])
def test_drives_force_down_against_a_static_target(human) -> None:
    z_start = np.array(ARM.position(Q0))
    z_hd = z_start + [0.02, -0.015, 0.0]
    log, est = closed_loop(None, lambda t: z_hd, 3.0, *human)
    f0 = log["f"][0]
    assert f0 == pytest.approx(human[1] * 0.025, rel=1e-9)  # G_H · |z_Hd − z(0)|
    assert log["f"][-500:].max() < 1e-3 * f0                 # |f| fell by more than 1000×
    assert np.linalg.norm(log["z_hat"][-1] - z_hd) < 1e-5    # ẑ_Hd → z_Hd
    assert np.linalg.norm(log["z"][-1] - z_hd) < 1e-5
    assert est.counts["rejected_inputs"] == 0


def test_without_learning_the_estimate_only_follows_the_robot() -> None:
    """Control experiment: with α_A = 0, ẑ_Hd = z and nothing is learned (the force is felt only
    through the robot's own compliance), so the learning law is what makes ẑ_Hd lead the robot."""
    z_start = np.array(ARM.position(Q0))
    z_hd = z_start + [0.02, -0.015, 0.0]
    log, est = closed_loop({"learning_rate": 0.0}, lambda t: z_hd, 0.3)
    assert np.allclose(log["z_hat"], log["z"], atol=1e-12)
    log_on, _ = closed_loop(None, lambda t: z_hd, 0.3)
    assert np.linalg.norm(log_on["z"][-1] - z_hd) < 0.5 * np.linalg.norm(log["z"][-1] - z_hd)


def test_handshake_converges_to_the_zero_force_trajectory() -> None:
    """Minimising |f| makes ẑ follow z*, C_H ż* = G_H (z_Hd − z*), which lags z_Hd by C_H/G_H.

    Independent check: for z_Hd = A sin ωt the first-order lag gives |z_Hd − z*| RMS =
    A ωτ / √(2 (1 + (ωτ)²)), τ = C_H/G_H.
    """
    c_h, g_h, amp, w = 20.0, 300.0, 0.03, 2 * math.pi
    z_c = np.array(ARM.position(Q0))
    log, est = closed_loop(None, lambda t: z_c + [0.0, amp * math.sin(w * t), 0.0], 4.0, c_h, g_h,
                           noise_n=0.02)
    tau = c_h / g_h
    z_star = np.empty_like(log["z_hd"])
    zs = z_c.copy()
    for k, zh in enumerate(log["z_hd"]):
        zs = zs + T / tau * (zh - zs)
        z_star[k] = zs
    tail = slice(2000, None)
    err_star = np.sqrt(np.mean(np.sum((log["z_hat"][tail] - z_star[tail]) ** 2, axis=1)))
    err_hd = np.sqrt(np.mean(np.sum((log["z_hat"][tail] - log["z_hd"][tail]) ** 2, axis=1)))
    lag_rms = amp * w * tau / math.sqrt(2 * (1 + (w * tau) ** 2))
    assert err_star < 0.5e-3
    assert err_hd == pytest.approx(lag_rms, rel=0.1)
    assert np.sqrt(np.mean(log["f"][tail] ** 2)) < 0.1  # N, vs G_H·A ≈ 9 N if the robot stood still


def test_planar_arm_learns_only_in_its_plane() -> None:
    est = IntentionEstimator(ARM, None, T, initial_position=Q0)
    out = None
    for k in range(200):
        out = est.update(JointStateSample(k, Q0, np.zeros(2), np.zeros(2)), WrenchSample(k, np.array([0.5, 0.5, 3.0])))
    assert est.axes == (0, 1)
    assert out.cartesian[2] == pytest.approx(ARM.position(Q0)[2])
    assert out.cartesian[0] > ARM.position(Q0)[0]  # the offset grows along +f (the stable sign)


def test_outputs_follow_a_prescribed_motion_without_force() -> None:
    """No force, no learning: q̂ = q and q̂̇ = q̇ exactly; q̂̈ is the filtered q̈ (finite, close)."""
    est = IntentionEstimator(ARM, None, T, initial_position=Q0)
    w = 2 * math.pi
    for k in range(1500):
        t = k * T
        q = Q0 + 0.1 * np.array([math.sin(w * t), math.cos(w * t)])
        dq = 0.1 * w * np.array([math.cos(w * t), -math.sin(w * t)])
        out = est.update(JointStateSample(k, q, dq, np.zeros(2)), WrenchSample(k, np.zeros(3)))
        assert np.allclose(out.position, q, atol=1e-12)
        assert np.allclose(out.velocity, dq, atol=1e-12)
    ddq_true = -0.1 * w * w * np.array([math.sin(w * t), math.cos(w * t)])
    assert np.allclose(out.acceleration, ddq_true, atol=0.1 * 0.1 * w * w)  # 10 % (filter delay 2/ω)


@pytest.mark.parametrize("bad", ["q", "dq", "f", "f_inf", "shape"])
def test_non_finite_input_holds_and_counts(bad: str) -> None:
    est = IntentionEstimator(ARM, None, T, initial_position=Q0)
    good_js = JointStateSample(0, Q0, np.zeros(2), np.zeros(2))
    last = None
    for k in range(50):
        last = est.update(JointStateSample(k, Q0, np.zeros(2), np.zeros(2)), WrenchSample(k, np.array([1.0, 0.0, 0.0])))
    q, dq, f = Q0.copy(), np.zeros(2), np.array([1.0, 0.0, 0.0])
    if bad == "q":
        q[1] = np.nan
    elif bad == "dq":
        dq[0] = np.inf
    elif bad == "f":
        f[0] = np.nan
    elif bad == "f_inf":
        f = np.array([np.inf, -np.inf, 0.0])
    else:
        q = np.zeros(3)
    weights = {a: list(w) for a, w in est.weights.items()}
    out = est.update(JointStateSample(50, q, dq, np.zeros(2)), WrenchSample(50, f))
    assert est.counts["rejected_inputs"] == 1
    assert out.stamp_ns == 50
    for name in ("position", "velocity", "acceleration", "cartesian"):
        assert np.array_equal(getattr(out, name), getattr(last, name))
        assert np.isfinite(getattr(out, name)).all()
    assert est.weights == weights  # nothing learned from the bad sample
    nxt = est.update(good_js, WrenchSample(0, np.zeros(3)))
    assert np.isfinite(nxt.position).all() and est.counts["rejected_inputs"] == 1


def test_bad_first_input_publishes_the_initial_position() -> None:
    est = IntentionEstimator(ARM, None, T, initial_position=Q0)
    out = est.update(JointStateSample(7, np.array([np.nan, 0.0]), np.zeros(2), np.zeros(2)), None)
    assert np.array_equal(out.position, Q0) and out.stamp_ns == 7
    assert np.allclose(out.cartesian, ARM.position(Q0))


def test_missing_and_mismatched_wrench_are_counted() -> None:
    est = IntentionEstimator(ARM, None, T)
    est.update(JointStateSample(1, Q0, np.zeros(2), np.zeros(2)), None)
    est.update(JointStateSample(2, Q0, np.zeros(2), np.zeros(2)), WrenchSample(1, np.zeros(3)))
    assert est.counts["missing_force"] == 1 and est.counts["stamp_mismatch"] == 1


def test_projection_bounds_the_offset() -> None:
    est = IntentionEstimator(ARM, {"max_offset_m": 0.004, "leakage_per_s": 0.0}, T, initial_position=Q0)
    z0 = np.array(ARM.position(Q0))
    for k in range(3000):  # a large constant force on a robot that does not move
        out = est.update(JointStateSample(k, Q0, np.zeros(2), np.zeros(2)), WrenchSample(k, np.array([5.0, -5.0, 0])))
    assert np.all(np.abs(out.cartesian - z0) <= 0.004 + 1e-12)
    assert est.counts["offset_saturated"] > 0


def test_leakage_decays_the_offset() -> None:
    est = IntentionEstimator(ARM, {"leakage_per_s": 2.0}, T, initial_position=Q0)
    z0 = np.array(ARM.position(Q0))
    for k in range(200):
        est.update(JointStateSample(k, Q0, np.zeros(2), np.zeros(2)), WrenchSample(k, np.array([1.0, 0, 0])))
    o1 = est.offset[0]
    for k in range(200, 1200):
        out = est.update(JointStateSample(k, Q0, np.zeros(2), np.zeros(2)), WrenchSample(k, np.zeros(3)))
    assert o1 > 0.0
    assert out.cartesian[0] - z0[0] == pytest.approx(o1 * math.exp(-2.0), rel=0.02)


def test_reset_forgets_the_weights() -> None:
    est = IntentionEstimator(ARM, None, T, initial_position=Q0)
    for k in range(100):
        est.update(JointStateSample(k, Q0, np.zeros(2), np.zeros(2)), WrenchSample(k, np.array([1.0, 0, 0])))
    est.reset()
    out = est.update(JointStateSample(100, Q0, np.zeros(2), np.zeros(2)), WrenchSample(100, np.array([1.0, 0, 0])))
    assert np.allclose(out.position, Q0, atol=1e-12)


@pytest.mark.parametrize("key,value", [("learning_rate", -1.0), ("rbf_width", 0.0), ("filter_bandwidth_hz", "x"),
                                       ("ik", "magic"), ("no_such_key", 1.0), ("rbf_centres", [1.0, 0.0])])
def test_bad_parameter_is_named(key: str, value) -> None:
    with pytest.raises(ParameterError, match=f"estimator.params.{key}|{key}"):
        IntentionEstimator(ARM, {key: value}, T, param_prefix="estimator.params.")


def test_every_parameter_has_a_doc() -> None:
    assert all(f.doc for f in PARAMS.values())


def test_intention_is_clamped_into_the_joint_limits() -> None:
    lo, hi = [-1.0, 0.0], [1.0, Q0[1] + 0.001]
    est = IntentionEstimator(ARM, {"leakage_per_s": 0.0}, T, initial_position=Q0, joint_limits=(lo, hi))
    q = Q0.copy()
    out = None
    for k in range(500):  # push the elbow open: q̂₂ would leave the range
        jac = np.array(ARM.jacobian(q))
        f = np.linalg.pinv(jac.T) @ np.array([0.0, 2.0])
        out = est.update(JointStateSample(k, q, np.zeros(2), np.zeros(2)), WrenchSample(k, f))
    assert out.position[1] <= hi[1] + 1e-15 and est.counts["joint_limited"] > 0
    with pytest.raises(ParameterError, match="joint_limits"):
        IntentionEstimator(ARM, None, T, joint_limits=([0.0, 0.0], [1.0, -1.0]))


# ------------------------------------------------------------------- lead (lead_zero_rad_s, E10)
def test_lead_adds_the_low_passed_force_times_beta() -> None:
    """Static arm, constant force: the lead changes nothing but the offset, and by exactly
    β·(1 − (1 − a)^k) f with β = α_A(1/ω_i − 1/ω_d), a = 1 − e^(−ω_d T) (the weights, which see S of
    f, z, ż only, are the same with and without it)."""
    alpha, wi, wd = 0.02, 80.0, 200.0 / 1.5
    plain = IntentionEstimator(ARM, {"learning_rate": alpha, "pd_zero_rad_s": wd}, T, initial_position=Q0)
    lead = IntentionEstimator(ARM, {"learning_rate": alpha, "pd_zero_rad_s": wd, "lead_zero_rad_s": wi}, T,
                              initial_position=Q0)
    f = np.array([0.7, -0.4, 0.0])
    beta, a = alpha * (1.0 / wi - 1.0 / wd), 1.0 - math.exp(-wd * T)
    for k in range(1, 60):
        js = JointStateSample(k, Q0.copy(), np.zeros(2), np.zeros(2))
        plain.update(js, WrenchSample(k, f))
        lead.update(js, WrenchSample(k, f))
        assert lead.weights == plain.weights
        expected = beta * (1.0 - (1.0 - a) ** k) * f
        assert np.allclose(np.array(lead.offset) - np.array(plain.offset), expected, atol=1e-15)


def test_lead_moves_the_loop_zero_to_lead_zero() -> None:
    """The algebra the lead rests on: (α/s + β ω_d/(s + ω_d)) (ω_n² + 2ζω_n s) = α ω_n² (1 + s/ω_i)/s,
    checked on the imaginary axis (the players' PD turns the offset o into z̈ = (ω_n² + 2ζω_n s) o)."""
    alpha, wn, zeta, wi = 0.02, 200.0, 0.75, 80.0
    wd = wn / (2 * zeta)
    beta = alpha * (1.0 / wi - 1.0 / wd)
    for w in (1.0, 30.0, 133.0, 700.0):
        s = 1j * w
        lhs = (alpha / s + beta * wd / (s + wd)) * (wn**2 + 2 * zeta * wn * s)
        assert lhs == pytest.approx(alpha * wn**2 * (1 + s / wi) / s, rel=1e-12)


def test_lead_must_sit_below_the_pd_zero() -> None:
    with pytest.raises(ParameterError, match="lead_zero_rad_s"):
        IntentionEstimator(ARM, {"lead_zero_rad_s": 150.0, "pd_zero_rad_s": 133.3}, T)
    with pytest.raises(ParameterError, match="lead_zero_rad_s"):
        IntentionEstimator(ARM, {"lead_zero_rad_s": 50.0}, T)      # ω_d unknown (0)


def test_estimated_force_scenarios_get_the_lead() -> None:
    """make_estimator: ω_d from the players' ω_n/(2ζ); with f̂ the lead at 0.6 ω_d and α_A 0.02, with the
    handle sensor no lead (the paper's law)."""
    from mrm_common.scenario import load_scenario
    from mrm_control.estimator_factory import ESTIMATED_FORCE_LEAD_ZERO_RATIO, make_estimator
    from mrm_description.robot_spec import load_robot

    over = {"controller.params": {"bandwidth_rad_s": 150.0, "damping_ratio": 0.8}}
    for source, lead in (("measured", 0.0), ("estimated", ESTIMATED_FORCE_LEAD_ZERO_RATIO * 150.0 / 1.6)):
        sc = load_scenario("nominal", {**over, "human.force_source": source})
        est = make_estimator(sc, load_robot(sc.robot_path))
        assert est.params["pd_zero_rad_s"] == pytest.approx(150.0 / 1.6)
        assert est.params["lead_zero_rad_s"] == pytest.approx(lead)
        assert est.params["learning_rate"] == (0.02 if source == "estimated" else PARAMS["learning_rate"].default)
