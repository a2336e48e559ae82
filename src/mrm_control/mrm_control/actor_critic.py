"""Baseline `actor_critic`: actor–critic–identifier ADP tracking control (the paper's "existing" method).

A standard method of the ADP tracking literature, per joint: an RBF network identifies the
unknown joint dynamics online, a critic approximates the value of the tracking error and the
actor follows the critic — the actor–critic–identifier architecture of Bhasin, Kamalapurkar,
Johnson, Vamvoudakis, Lewis & Dixon, *A novel actor–critic–identifier architecture for
approximate optimal control of uncertain nonlinear systems*, Automatica 49(1):82-92, 2013, in
the tracking form of Kamalapurkar, Dinh, Bhasin & Dixon, *Approximate optimal trajectory
tracking for continuous-time nonlinear systems*, Automatica 51:40-48, 2015 (steady-state
feed-forward u_d from the desired dynamics plus the optimal error feedback μ). No model: no
friction, τ_s or coupling feed-forward (eq. 24) — the network must learn them; no fuzzy logic,
no game (no neighbour terms). Joint model ë = F(x) + g u − q̈_d with g = 1/(I_m γ) known:

    identifier  F̂ = θᵀσ(q̇_d): Gaussian RBFs of q̇_d plus a constant (the joint's friction and load as
                seen along the desired motion; the torque sensor is not used: τ_s responds to u within a
                cycle, so as a regressor it is collinear with the command and the fit degenerates)
    critic      Ĵ = J₀ Ŵ_cᵀφ(s), φ = (s1², s1 s2, s2²), Ŵ_c ← Ŵ_c − α T e_c σ/(1 + σᵀσ),
                σ = ∇φ·(ė/E, â/V) with â = the identified realised error acceleration
    actor       a_fb = −(J₀/2rV) Ŵ_aᵀ ∂φ/∂s2,  Ŵ_a ← Ŵ_a − α_a T (Ŵ_a − Ŵ_c)
    control     u = (LP(q̈_d) + a_fb − F̂)/g

Departures (docs/algorithm.md, "Baselines"): the identifier is trained by the same measured
window regression as `fuzzy_nzsg`'s (:mod:`mrm_control.identifier`) instead of the paper's
dynamic-NN identifier with a RISE term, and the critic/actor laws are the normalised-gradient
ones `fuzzy_nzsg` uses, so the comparison isolates the model-based compensator + fuzzy critic +
structured mismatch features against learning the dynamics from scratch.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

from mrm_common.schema import Field
from mrm_common.signals import ControlOutput, IntentionSample, JointMeasurement, PlayerState
from mrm_control.compensator import JointEstimate
from mrm_control.critic import CostDesign
from mrm_control.fuzzy import PolynomialBasis
from mrm_control.identifier import WindowIdentifier
from mrm_control.player import LEARNING_PARAMS
from mrm_control.player_common import (design_bandwidth, DESIGN_PARAMS, JointInput, LearningPlayer, build_output, check_params,
                                       critic_state, safe_output, saturate)
from mrm_control.rule_critic import RuleCritic
from mrm_control.weights import load_joint_weights, save_joint_weights

PARAMS: dict[str, Field] = {
    **DESIGN_PARAMS,
    **{k: v for k, v in LEARNING_PARAMS.items() if k in (
        "learning_rate", "initial_weight_scale", "mf_position_range_rad", "mf_velocity_range_rad_s",
        "guard_max_error_rad", "guard_max_velocity_error_rad_s", "guard_weight_radius", "guard_max_residual",
        "identifier_window_s")},
    "actor_rate": Field("float", default=50.0, low=0.0, high=1e5, doc="α_a: actor-to-critic tracking rate [1/s]"),
    "rbf_centres": Field("int", default=13, low=3, high=101,
                         doc="Gaussian RBF centres of the identifier, evenly over ± the joint velocity limit"),
    "acceleration_filter_hz": Field("float", default=10.0, low=0.0, high=10000.0,
                                    doc="low-pass corner on the q̈_d feed-forward [Hz] (0 = none)"),
}


def _lowpass_alpha(hz: float, period_s: float) -> float:
    return 1.0 if hz <= 0.0 else 1.0 - math.exp(-2.0 * math.pi * hz * period_s)


class ActorCriticPlayer(LearningPlayer):
    """Single-joint actor–critic–identifier (RBF identifier of the joint dynamics, no model)."""

    name = "actor_critic"
    PARAMS = PARAMS

    def __init__(self, est: JointEstimate, params: Mapping | None, period_s: float,
                 neighbours: tuple[int, ...] | None = None, weights: list[float] | None = None) -> None:
        p = design_bandwidth(check_params(self.name, params, PARAMS), period_s)
        self.params = p
        self.est = est
        self.joint_index = est.joint_index
        self.neighbours = ()
        d = CostDesign(p["bandwidth_rad_s"], p["damping_ratio"], 0.0, p["mf_position_range_rad"],
                       p["mf_velocity_range_rad_s"])
        self._use_design(d, est)
        self._rate = p["learning_rate"] * period_s
        self._actor_rate = min(1.0, p["actor_rate"] * period_s)
        self.optimum = list(d.own_weights())
        m = p["rbf_centres"]
        vmax = est.velocity_limit
        self._centres = [-vmax + 2.0 * vmax * i / (m - 1) for i in range(m)]
        self._inv_width = (m - 1) / (2.0 * vmax)          # width = centre spacing
        n_id = m + 1
        a_max = est.g * est.motor_torque_limit             # no network output beyond the actuator
        tw = p["identifier_window_s"] or 4.0 / (d.damping * d.bandwidth)
        nw = max(2, int(round(tw / period_s)))
        # σ is dimensionless (≤ 1 per RBF): Ψ_ref = T_w, one fully active feature over the window
        self.identifier = WindowIdentifier(nw, period_s, self._rate, nw * period_s, [-a_max] * n_id, [a_max] * n_id)
        if weights is None:
            weights = [p["initial_weight_scale"] * w for w in self.optimum] * 2
        self.critic = RuleCritic(PolynomialBasis, 0, weights[:3])
        self.actor = [float(w) for w in weights[3:6]]
        if len(weights) > 6:
            self.identifier.theta = [float(w) for w in weights[6:6 + n_id]]
        self.guard = self._make_guard(p, self.optimum * 2)
        self.guard.check_weights(self.actor, 1)
        self.inputs = JointInput(est.joint_index, 0.0, period_s, p["intention_extrapolation"])
        self._acc_alpha = _lowpass_alpha(p["acceleration_filter_hz"], period_s)
        self._acc_f: float | None = None
        self._labels = (("critic", 3), ("actor", 3), ("identifier", n_id))

    @property
    def labels(self) -> tuple[tuple[str, int], ...]:
        return self._labels

    @property
    def weights(self) -> list[float]:
        return self.critic.w + self.actor + self.identifier.theta

    def reset(self) -> None:
        self.inputs.reset()
        self.identifier.reset()
        self._acc_f = None
        self.guard.clear()
        self.guard.check_weights(self.actor, 1)
        self.guard.check_learning(self.critic.w + self.actor, 0.0, 0.0)

    def save_weights(self, path: Path) -> None:
        save_joint_weights(path, self.joint_index, self.weights, self.labels, self.meta)

    def load_weights(self, path: Path) -> None:
        w = load_joint_weights(path, self.joint_index, len(self.weights), self.meta)
        self.critic.w, self.actor, self.identifier.theta = w[:3], w[3:6], w[6:]
        self.guard.clear()
        self.guard.check_weights(self.actor, 1)

    def features(self, vd: float) -> list[float]:
        """σ: Gaussian RBFs of q̇_d (width = the centre spacing), then 1."""
        iw = self._inv_width
        out = []
        for c in self._centres:
            x = (vd - c) * iw
            out.append(math.exp(-x * x) if -6.0 < x < 6.0 else 0.0)
        out.append(1.0)
        return out

    def _lowpass(self, x: float, state: float | None, alpha: float) -> float:
        return x if state is None else state + alpha * (x - state)

    def update(self, measurement: JointMeasurement, intention: IntentionSample | None,
               neighbour_states: Mapping[int, PlayerState]) -> ControlOutput:
        m = measurement
        read = self.inputs.read(m, intention)
        if read is None:
            return safe_output(m.stamp_ns, self.joint_index, self._gamma, m.velocity, self._kd / self._g, self._limit,
                               m.position)
        q, dq, _, qd, vd, ad = read
        e, de = q - qd, dq - vd
        self._acc_f = acc = self._lowpass(ad, self._acc_f, self._acc_alpha)
        guard, critic, actor, ident = self.guard, self.critic, self.actor, self.identifier
        learning = not (guard.tripped or guard.check_state(e, de))
        E, V, g = self._E, self._V, self._g
        sigma = self.features(vd)
        f_hat = 0.0
        for t, s in zip(ident.theta, sigma):
            f_hat += t * s
        if learning:
            ident.observe(e)
            s1, s2 = e / E, de / V
            critic.policy_gradient(s1, s2)  # caches the features for learn()
            a_fb = -self._policy_scale * (actor[1] * s1 + 2.0 * actor[2] * s2)
        else:
            a_fb = -(self._kp * e + self._kd * de)
        u, clipped = saturate((acc + a_fb - f_hat) / g, self._limit)
        a = g * u - acc                   # the commanded error acceleration (model part of ë)
        status = "saturated" if clipped else "ok"
        v = a + f_hat                     # identified realised error acceleration
        if learning:
            ident.push([a] + sigma)
            utility = self._qe * e * e + self._qv * de * de + (self._r / self._j0) * v * v
            res = critic.learn(de / E, v / V, utility, [], self._rate)
            k = self._actor_rate
            wc = critic.w
            for j in range(3):
                actor[j] -= k * (actor[j] - wc[j])
            if guard.check_learning(wc + actor, critic.value, res):
                status = "fallback"
        else:
            status = "fallback"
        cstate = critic_state(m.stamp_ns, self.joint_index, self.weights, critic.value * self._j0,
                              critic.residual, self.labels)
        return build_output(m.stamp_ns, self.joint_index, self._gamma, u, q, dq, ad + v, u, status, cstate,
                            {"e": e, "de": de, "u1": (acc - f_hat) / g, "u2": a_fb / g})
