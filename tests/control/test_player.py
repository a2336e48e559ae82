"""fuzzy_nzsg and baseline players: divergence guard, torque limits, bad input, weights on disk, parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrm_common.errors import ParameterError
from mrm_common.signals import IntentionSample, JointMeasurement, PlayerState
from mrm_control.actor_critic import ActorCriticPlayer
from mrm_control.compensator import JointEstimate
from mrm_control.pd import PdCompPlayer, PdPlayer
from mrm_control.player import FuzzyNzsgPlayer
from mrm_control.weights import WeightsFileError

LIMIT = 0.12  # motor-side torque limit [N·m]


def est(i: int = 1, n: int = 2) -> JointEstimate:
    return JointEstimate(i, n, 100.0, 1.2e-5, 0.012, 0.03, 0.04, 20.0, LIMIT, coupling_d={1: 1.0} if i == 2 else {},
                         chain_g=(1 / 1.2e-3, 1 / 1.2e-3))


def run_toy(player, seconds=2.0, T=1e-3, bad_after=None):
    """Single joint with link inertia, a spring-like human and friction; q_d = 0.05 sin(2π t)."""
    M, K = 0.05, 20.0
    q = dq = tau = 0.0
    prev = None
    outs = []
    for k in range(int(seconds / T)):
        t = k * T
        w = 2 * math.pi
        meas = JointMeasurement(k, q, dq, tau)
        if bad_after is not None and k >= bad_after:
            meas = JointMeasurement(k, math.nan, dq, math.inf)
        out = player.update(meas, prev, {})
        outs.append(out)
        prev = IntentionSample(k, np.array([0.05 * math.sin(w * t), 0.0]), np.array([0.05 * w * math.cos(w * t), 0.0]),
                               np.array([-0.05 * w * w * math.sin(w * t), 0.0]), np.zeros(3))
        u = out.motor_torque
        for _ in range(4):
            fr = 0.0135 * dq + (0.044 * math.exp(-17 * dq * dq) + 0.033) * math.tanh(dq / 1e-3)
            acc = (u - K * q / 100 - fr) / (1.2e-5 * 100 + M / 100)
            dq += T / 4 * acc
            q += T / 4 * dq
        tau = M * acc + K * q
    return outs


def rms_error(outs, skip=500):
    e = np.array([o.extras["e"] for o in outs[skip:]])
    return float(np.sqrt(np.mean(e ** 2)))


@pytest.mark.parametrize("cls", [FuzzyNzsgPlayer, PdCompPlayer, PdPlayer, ActorCriticPlayer])
def test_players_track_and_respect_the_torque_limit(cls):
    outs = run_toy(cls(est(), {}, 1e-3))
    assert all(abs(o.motor_torque) <= LIMIT + 1e-15 for o in outs)
    assert all(o.command.effort == pytest.approx(100.0 * o.motor_torque) for o in outs)
    assert rms_error(outs) < 6e-3
    assert all(o.status != "fallback" for o in outs)


def test_compensation_beats_plain_feedback():
    assert rms_error(run_toy(FuzzyNzsgPlayer(est(), {}, 1e-3))) < 0.3 * rms_error(run_toy(PdPlayer(est(), {}, 1e-3)))


def test_guard_trips_at_once_on_an_inadmissible_initial_critic():
    p = FuzzyNzsgPlayer(est(), {}, 1e-3)
    bad = [-w for w in p.optimum]  # negative gains: positive feedback
    p = FuzzyNzsgPlayer(est(), {}, 1e-3, weights=bad)
    outs = run_toy(p, seconds=1.0)
    assert all(o.status == "fallback" for o in outs)
    assert "inadmissible" in p.guard.reason
    assert all(abs(o.motor_torque) <= LIMIT for o in outs)
    assert rms_error(outs) < 6e-3  # the fallback (PD + compensator) keeps tracking


def test_guard_trips_when_learning_diverges_and_torque_stays_bounded():
    p = FuzzyNzsgPlayer(est(), {"learning_rate": 1e5, "initial_weight_scale": 0.3}, 1e-3)
    outs = run_toy(p, seconds=2.0)
    statuses = [o.status for o in outs]
    assert "fallback" in statuses
    first = statuses.index("fallback")
    assert all(s == "fallback" for s in statuses[first:])  # latched
    assert all(math.isfinite(o.motor_torque) and abs(o.motor_torque) <= LIMIT for o in outs)
    assert p.guard.reason


def test_guard_trips_on_tracking_error_bound():
    p = FuzzyNzsgPlayer(est(), {"guard_max_error_rad": 1e-3}, 1e-3)
    out = p.update(JointMeasurement(0, 0.0, 0.0, 0.0),
                   IntentionSample(0, np.array([0.5, 0.0]), np.zeros(2), np.zeros(2), np.zeros(3)), {})
    assert out.status == "fallback" and "|e|" in p.guard.reason
    assert abs(out.motor_torque) <= LIMIT


@pytest.mark.parametrize("cls", [FuzzyNzsgPlayer, PdCompPlayer, PdPlayer, ActorCriticPlayer])
def test_non_finite_measurements_give_a_safe_finite_torque(cls):
    outs = run_toy(cls(est(), {}, 1e-3), seconds=0.5, bad_after=300)
    for o in outs[300:]:
        assert o.status == "fallback"
        assert math.isfinite(o.motor_torque) and abs(o.motor_torque) <= LIMIT
        assert math.isfinite(o.command.effort)


def test_non_finite_intention_holds_position():
    p = FuzzyNzsgPlayer(est(), {}, 1e-3)
    nan = IntentionSample(0, np.array([math.nan, 0.0]), np.zeros(2), np.zeros(2), np.zeros(3))
    out = p.update(JointMeasurement(0, 0.1, 0.0, 0.0), nan, {})
    assert math.isfinite(out.motor_torque) and abs(out.extras["e"]) < 1e-12


def test_weights_save_load_round_trip(tmp_path):
    f = tmp_path / "w.npz"
    a1, a2 = FuzzyNzsgPlayer(est(1), {}, 1e-3), FuzzyNzsgPlayer(est(2), {}, 1e-3)
    run_toy(a1, seconds=0.5)
    a1.save_weights(f)
    a2.critic.w = [w * 1.1 for w in a2.critic.w]
    a2.save_weights(f)  # same file, second joint
    b1 = FuzzyNzsgPlayer(est(1), {"initial_weight_scale": 0.3}, 1e-3)
    b2 = FuzzyNzsgPlayer(est(2), {"initial_weight_scale": 0.3}, 1e-3)
    b1.load_weights(f)
    b2.load_weights(f)
    assert b1.critic.w == a1.critic.w and b2.critic.w == a2.critic.w
    assert b1.critic.w != a2.critic.w


def test_weights_from_another_scaling_or_controller_are_refused(tmp_path):
    f = tmp_path / "w.npz"
    FuzzyNzsgPlayer(est(), {}, 1e-3).save_weights(f)
    with pytest.raises(WeightsFileError, match="learned as"):
        FuzzyNzsgPlayer(est(), {"mf_position_range_rad": 0.004}, 1e-3).load_weights(f)
    with pytest.raises(WeightsFileError, match="needs 20"):  # 3 critic + 3 actor + 14 identifier
        ActorCriticPlayer(est(), {}, 1e-3).load_weights(f)
    with pytest.raises(WeightsFileError, match="no weights for joint_2"):
        FuzzyNzsgPlayer(est(2), {}, 1e-3).load_weights(f)
    with pytest.raises(WeightsFileError, match="not found"):
        FuzzyNzsgPlayer(est(), {}, 1e-3).load_weights(tmp_path / "missing.npz")


def test_actor_critic_weights_round_trip(tmp_path):
    f = tmp_path / "ac.npz"
    a = ActorCriticPlayer(est(), {"initial_weight_scale": 0.5}, 1e-3)
    run_toy(a, seconds=0.5)
    a.save_weights(f)
    b = ActorCriticPlayer(est(), {}, 1e-3)
    b.load_weights(f)
    assert b.critic.w == a.critic.w and b.actor == a.actor and b.identifier.theta == a.identifier.theta
    assert any(a.identifier.theta)  # the identifier learned something in 0.5 s


def test_fuzzy_nzsg_mismatch_weights_round_trip(tmp_path):
    f = tmp_path / "fz.npz"
    a = FuzzyNzsgPlayer(est(), {}, 1e-3)
    run_toy(a, seconds=0.5)
    a.save_weights(f)
    b = FuzzyNzsgPlayer(est(), {}, 1e-3)
    b.load_weights(f)
    assert b.critic.w == a.critic.w and b.identifier.theta == a.identifier.theta and any(a.identifier.theta)


@pytest.mark.parametrize("key,value,match", [
    ("learning_rate", -1.0, "controller.params.learning_rate.*>= 0"),
    ("damping_ratio", 0.5, "controller.params.damping_ratio.*>= 0.71"),
    ("bogus", 1.0, "controller.params.bogus.*unknown key"),
    ("bandwidth_rad_s", "fast", "bandwidth_rad_s.*number"),
])
def test_bad_parameters_are_named(key, value, match):
    with pytest.raises(ParameterError, match=match):
        FuzzyNzsgPlayer(est(), {key: value}, 1e-3)


def test_pd_rejects_learning_parameters():
    with pytest.raises(ParameterError, match="learning_rate"):
        PdPlayer(est(), {"learning_rate": 1.0}, 1e-3)


def test_neighbour_costs_enter_the_residual():
    """The nonzero-sum game: a neighbour's control effort changes player 2's Hamiltonian residual."""
    p = FuzzyNzsgPlayer(est(2), {"learning_rate": 0.0}, 1e-3)
    intent = IntentionSample(0, np.array([0.0, 0.0]), np.zeros(2), np.zeros(2), np.zeros(3))
    meas = JointMeasurement(0, 0.001, 0.0, 0.0)
    p.update(meas, intent, {1: PlayerState(0, 1, 0.0, 0.0, 0.0, 0.0)})
    r0 = p.critic.residual
    p.update(meas, intent, {1: PlayerState(0, 1, 0.0, 0.0, 0.0, 0.01)})
    r1 = p.critic.residual
    g1 = 1 / 1.2e-3
    expected = (g1 * 0.01) ** 2 / p.design.j0  # ρ r a_1² / J₀ with ρ = r = 1
    assert r1 - r0 == pytest.approx(expected, rel=1e-9)
    assert p.critic.labels == (("own", 27), ("neighbours", 3))


def test_reset_keeps_weights():
    p = FuzzyNzsgPlayer(est(), {"initial_weight_scale": 0.5}, 1e-3)
    run_toy(p, seconds=0.3)
    w = list(p.critic.w)
    p.reset()
    assert p.critic.w == w


def test_projection_keeps_a_very_cold_critic_admissible_and_learning():
    p = FuzzyNzsgPlayer(est(), {"initial_weight_scale": 0.05, "learning_rate": 50.0}, 1e-3)
    outs = run_toy(p, seconds=3.0)
    assert all(o.status != "fallback" for o in outs)
    for k in range(9):
        for j in (1, 2):
            assert p.critic.w[3 * k + j] >= 0.02 * p.optimum[3 * k + j] - 1e-15
    e_first = rms_error(outs[:1000], skip=100)
    e_last = rms_error(outs[-1000:], skip=0)
    assert e_last < 0.7 * e_first  # it learns



def test_reset_clears_a_state_trip_but_not_bad_weights():
    p = FuzzyNzsgPlayer(est(), {"guard_max_error_rad": 1e-3}, 1e-3)
    far = IntentionSample(0, np.array([0.5, 0.0]), np.zeros(2), np.zeros(2), np.zeros(3))
    assert p.update(JointMeasurement(0, 0.0, 0.0, 0.0), far, {}).status == "fallback"
    p.reset()
    assert not p.guard.tripped
    assert p.update(JointMeasurement(1, 0.0, 0.0, 0.0), None, {}).status == "ok"
    p.critic.w[4] = math.nan
    p.reset()
    assert p.guard.tripped
