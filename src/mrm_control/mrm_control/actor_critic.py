"""Baseline `actor_critic`: the paper's "existing learning-based" tracking control.

An online actor–critic for each joint alone (cf. the paper's refs. [35, 36]): no fuzzy
logic (critic over plain quadratic polynomial features (s1², s1 s2, s2²) of the normalised
error state), no model compensation (no friction, inertia, τ_s or coupling feed-forward)
and no game (no neighbour terms). Same cost, scaling, normalised-gradient critic law and
divergence guard as `fuzzy_nzsg`, so the comparison isolates fuzzy logic + compensation +
the nonzero-sum game:

    critic  Ĵ = J₀ Ŵ_cᵀ φ(s),   Ŵ_c ← Ŵ_c − α T e_c σ/(1 + σᵀσ),  σ = ∇φ·(ė/E, g u/V)
    actor   a = g u = −(J₀/2rV) Ŵ_aᵀ ∂φ/∂s2,   Ŵ_a ← Ŵ_a − α_a T (Ŵ_a − Ŵ_c)
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from mrm_common.schema import Field
from mrm_common.signals import ControlOutput, IntentionSample, JointMeasurement, PlayerState
from mrm_control.compensator import JointEstimate
from mrm_control.critic import CostDesign, Critic
from mrm_control.fuzzy import PolynomialBasis
from mrm_control.player import LEARNING_PARAMS
from mrm_control.player_common import (DESIGN_PARAMS, JointInput, LearningPlayer, build_output, check_params,
                                       critic_state, safe_output, saturate)
from mrm_control.weights import load_joint_weights, save_joint_weights

PARAMS: dict[str, Field] = {
    **DESIGN_PARAMS,
    **{k: v for k, v in LEARNING_PARAMS.items() if k not in ("neighbour_cost_weight", "policy_gradient", "admissible_floor")},
    "actor_rate": Field("float", default=50.0, low=0.0, high=1e5, doc="α_a: actor-to-critic tracking rate [1/s]"),
}


class ActorCriticPlayer(LearningPlayer):
    """Single-joint actor–critic without fuzzy logic and without compensation."""

    name = "actor_critic"
    PARAMS = PARAMS

    def __init__(self, est: JointEstimate, params: Mapping | None, period_s: float,
                 neighbours: tuple[int, ...] | None = None, weights: list[float] | None = None) -> None:
        p = check_params(self.name, params, PARAMS)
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
        if weights is None:
            weights = [p["initial_weight_scale"] * w for w in self.optimum] * 2
        self.critic = Critic(PolynomialBasis, 0, weights[:3])
        self.actor = [float(w) for w in weights[3:6]]
        self.guard = self._make_guard(p, self.optimum * 2)
        self.guard.check_weights(self.actor, 1)
        self.inputs = JointInput(est.joint_index, 0.0, period_s)  # no observer, τ_s unused

    @property
    def labels(self) -> tuple[tuple[str, int], ...]:
        return (("critic", 3), ("actor", 3))

    def reset(self) -> None:
        self.inputs.reset()
        self.guard.clear()
        self.guard.check_weights(self.actor, 1)
        self.guard.check_learning(self.critic.w + self.actor, 0.0, 0.0)

    def save_weights(self, path: Path) -> None:
        save_joint_weights(path, self.joint_index, self.critic.w + self.actor, self.labels, self.meta)

    def load_weights(self, path: Path) -> None:
        w = load_joint_weights(path, self.joint_index, 6, self.meta)
        self.critic.w, self.actor = w[:3], w[3:]
        self.guard.clear()
        self.guard.check_weights(self.actor, 1)

    def update(self, measurement: JointMeasurement, intention: IntentionSample | None,
               neighbour_states: Mapping[int, PlayerState]) -> ControlOutput:
        m = measurement
        read = self.inputs.read(m, intention)
        if read is None:
            return safe_output(m.stamp_ns, self.joint_index, self._gamma, m.velocity, self._kd / self._g, self._limit,
                               m.position)
        q, dq, _, qd, vd, ad = read
        e, de = q - qd, dq - vd
        guard, critic, actor = self.guard, self.critic, self.actor
        learning = not (guard.tripped or guard.check_state(e, de))
        E, V, g = self._E, self._V, self._g
        if learning:
            s1, s2 = e / E, de / V
            critic.policy_gradient(s1, s2)  # caches the features for learn()
            a = -self._policy_scale * (actor[1] * s1 + 2.0 * actor[2] * s2)
        else:
            a = -(self._kp * e + self._kd * de)
        u, clipped = saturate(a / g, self._limit)
        a = g * u
        status = "saturated" if clipped else "ok"
        if learning:
            utility = self._qe * e * e + self._qv * de * de + (self._r / self._j0) * a * a
            res = critic.learn(de / E, a / V, utility, [], self._rate)
            k = self._actor_rate
            wc = critic.w
            for j in range(3):
                actor[j] -= k * (actor[j] - wc[j])
            if guard.check_learning(wc + actor, critic.value, res):
                status = "fallback"
        else:
            status = "fallback"
        cstate = critic_state(m.stamp_ns, self.joint_index, critic.w + actor, critic.value * self._j0,
                              critic.residual, self.labels)
        return build_output(m.stamp_ns, self.joint_index, self._gamma, u, q, dq, ad + a, u, status, cstate,
                            {"e": e, "de": de, "u1": 0.0, "u2": u})
