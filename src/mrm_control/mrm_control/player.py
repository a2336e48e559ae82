"""`fuzzy_nzsg`: player i of the fuzzy-logic nonzero-sum game (paper eqs. 23-33, 37).

u_i = sat(u_i1 + û_i2):

* u_i1 — the compensator of eq. (24) with estimated parameters plus the coupling
  estimate Î_c from the neighbours (:mod:`mrm_control.compensator`);
* û_i2 = −½ R_ii⁻¹ g_i ∂Ĵ_i/∂ė_i (eq. 30) from the fuzzy critic Ĵ_i = Ŵ_icᵀφ_ic (eq. 29,
  :mod:`mrm_control.fuzzy`, :mod:`mrm_control.critic`); with R_ii = r g_i² this is the
  error acceleration a_i2 = g_i û_i2 = −(J₀ / 2 r V) ∂(Ŵᵀφ)/∂s2;
* the critic learns online by eq. (33) on the Hamiltonian residual eq. (31), whose
  utility contains the neighbours' control costs Σ_m ρ r (g_m û_m2)² read from their
  player states (the nonzero-sum game), and features of the neighbours' error states;
* a divergence guard (:mod:`mrm_control.guard`) latches a fallback to PD + compensator.

Inputs per cycle (contract): own JointMeasurement at t_k, the IntentionSample from k−1
and the neighbours' PlayerState from k−1. Effort command = γ_i u_i [N·m, output side].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

from mrm_common.schema import Field
from mrm_common.signals import ControlOutput, IntentionSample, JointMeasurement, PlayerState
from mrm_control.compensator import Compensator, JointEstimate
from mrm_control.critic import CostDesign, Critic
from mrm_control.fuzzy import N_RULES, FuzzyQuadraticBasis, quadratic_weights
from mrm_control.player_common import (COMPENSATOR_PARAMS, DESIGN_PARAMS, JointInput, LearningPlayer, build_output,
                                       check_params, critic_state, safe_output, saturate)
from mrm_control.weights import load_joint_weights, save_joint_weights

LEARNING_PARAMS: dict[str, Field] = {
    "learning_rate": Field("float", default=10.0, low=0.0, high=1e5, doc="α of eq. (33) [1/s] (0 = learning off)"),
    "initial_weight_scale": Field("float", default=1.0, low=0.0, high=100.0,
                                  doc="initial critic = this × the nominal optimum (cold start < 1)"),
    "neighbour_cost_weight": Field("float", default=1.0, low=0.0, high=1e3, doc="ρ: R_im = ρ R_mm"),
    "mf_position_range_rad": Field("float", default=0.002, low=1e-6, high=1.0,
                                   doc="E: centre of the Positive/Negative position-error MFs [rad]"),
    "mf_velocity_range_rad_s": Field("float", default=0.2, low=1e-5, high=100.0,
                                     doc="V: centre of the Positive/Negative velocity-error MFs [rad/s]"),
    "admissible_floor": Field("float", default=0.02, low=0.0, high=1.0,
                              doc="project each rule's gain weights (w2, w3) onto >= this × optimum (0 = off)"),
    "policy_gradient": Field("str", default="blended", choices=("blended", "exact"),
                             doc="û₂ from the exact ∂Ĵ/∂ė or the rules' blended local gradients (PDC)"),
    "guard_max_error_rad": Field("float", default=0.2, low=1e-4, high=10.0, doc="trip if |e| exceeds [rad]"),
    "guard_max_velocity_error_rad_s": Field("float", default=10.0, low=1e-3, high=1e3,
                                            doc="trip if |ė| exceeds [rad/s]"),
    "guard_weight_radius": Field("float", default=20.0, low=0.01, high=1e6,
                                 doc="trip if ‖Ŵ−Ŵ₀‖ > this × ‖Ŵ₀‖ (Ŵ₀ = nominal optimum)"),
    "guard_max_residual": Field("float", default=1e7, low=1.0, high=1e15, doc="trip if |e_ic| exceeds [1/s]"),
}

PARAMS: dict[str, Field] = {**DESIGN_PARAMS, **COMPENSATOR_PARAMS, **LEARNING_PARAMS}

_ADMISSIBILITY_EVERY = 200  # cycles between admissibility checks of the rule consequents


class FuzzyNzsgPlayer(LearningPlayer):
    """The paper's player for joint ``est.joint_index``.

    Args:
        est: the joint's estimated parameters (friction estimate, I_m, γ, limits, couplings).
        params: controller parameters (see :data:`PARAMS`), validated here.
        period_s: control period T [s].
        neighbours: joints whose player states this player reads (default: all others).
        weights: initial critic weights (default: ``initial_weight_scale`` × nominal optimum).

    Raises:
        ParameterError: a parameter is unknown or out of range (the key is named).
    """

    name = "fuzzy_nzsg"
    PARAMS = PARAMS

    def __init__(self, est: JointEstimate, params: Mapping | None, period_s: float,
                 neighbours: tuple[int, ...] | None = None, weights: list[float] | None = None) -> None:
        p = check_params(self.name, params, PARAMS)
        self.params = p
        self.est = est
        self.joint_index = est.joint_index
        self.neighbours = tuple(neighbours) if neighbours is not None else tuple(
            m for m in range(1, est.n_joints + 1) if m != est.joint_index)
        self._slot = {m: s for s, m in enumerate(self.neighbours)}
        self.period_s = period_s
        d = CostDesign(p["bandwidth_rad_s"], p["damping_ratio"], p["neighbour_cost_weight"],
                       p["mf_position_range_rad"], p["mf_velocity_range_rad_s"])
        self._use_design(d, est)
        self._rho_r = d.neighbour_weight * d.r / d.j0
        self._rate = p["learning_rate"] * period_s
        self._blended = p["policy_gradient"] == "blended"
        self.optimum = quadratic_weights(*d.own_weights(), N_RULES) + list(d.neighbour_weights()) * len(self.neighbours)
        if weights is None:
            weights = [p["initial_weight_scale"] * w for w in self.optimum]
        self.critic = Critic(FuzzyQuadraticBasis, len(self.neighbours), weights)
        if p["admissible_floor"] > 0.0:
            for k in range(N_RULES):
                for j in (1, 2):
                    self.critic.floors[3 * k + j] = p["admissible_floor"] * self.optimum[3 * k + j]
        self.compensator = Compensator(est, period_s, p["friction_sign_velocity_rad_s"], p["tau_s_feedforward_gain"],
                                       p["tau_s_filter_hz"], p["coupling_compensation"],
                                       p["acceleration_filter_hz"], p["friction_velocity_filter_hz"])
        self.guard = self._make_guard(p, self.optimum)
        self.guard.check_weights(self.critic.w, N_RULES)
        self.inputs = JointInput(est.joint_index, p["velocity_observer_hz"], period_s)
        self._cycles = 0
        self._prev_intention: IntentionSample | None = None

    # -- JointPlayer -------------------------------------------------------------------------
    def reset(self) -> None:
        self.inputs.reset()
        self.compensator.reset()
        self._cycles = 0
        self._prev_intention = None
        # a latched trip is re-evaluated on the kept weights: bad weights trip again at once
        self.guard.clear()
        self.guard.check_weights(self.critic.w, N_RULES)
        self.guard.check_learning(self.critic.w, 0.0, 0.0)

    def save_weights(self, path: Path) -> None:
        save_joint_weights(path, self.joint_index, self.critic.w, self.critic.labels, self.meta)

    def load_weights(self, path: Path) -> None:
        self.critic.w = load_joint_weights(path, self.joint_index, len(self.critic.w), self.meta)
        self.guard.clear()
        self.guard.check_weights(self.critic.w, N_RULES)

    def update(self, measurement: JointMeasurement, intention: IntentionSample | None,
               neighbour_states: Mapping[int, PlayerState]) -> ControlOutput:
        m = measurement
        read = self.inputs.read(m, intention)
        if read is None:
            return safe_output(m.stamp_ns, self.joint_index, self._gamma, m.velocity, self._kd / self._g, self._limit,
                               m.position)
        q, dq, tau, qd, vd, ad = read
        e, de = q - qd, dq - vd
        u1 = self.compensator(vd, ad, tau, neighbour_states)
        guard = self.guard
        learning = not (guard.tripped or guard.check_state(e, de))
        critic = self.critic
        E, V, g = self._E, self._V, self._g
        if learning:
            s1, s2 = e / E, de / V
            a2 = -self._policy_scale * critic.policy_gradient(s1, s2, self._blended)
        else:
            a2 = -(self._kp * e + self._kd * de)
        u, clipped = saturate(u1 + a2 / g, self._limit)
        u2 = u - u1
        a2 = g * u2
        if learning:
            nb = []
            cost_nb = 0.0
            for j, st in neighbour_states.items():
                slot = self._slot.get(j)
                if slot is None:
                    continue
                qj, vj = self.inputs.desired.joint(self._prev_intention, j)  # what player j used at k−1
                aj = self.est.g_of(j) * st.u2
                ej, dej = st.position - qj, st.velocity - vj
                if not (math.isfinite(ej) and math.isfinite(dej) and math.isfinite(aj)):
                    continue
                cost_nb += aj * aj
                nb.append((slot, ej / E, dej / V, dej / E, aj / V))
            utility = self._qe * e * e + self._qv * de * de + (self._r / self._j0) * a2 * a2 + self._rho_r * cost_nb
            res = critic.learn(de / E, a2 / V, utility, nb, self._rate)
            self._cycles += 1
            if guard.check_learning(critic.w, critic.value, res) or (
                    self._cycles % _ADMISSIBILITY_EVERY == 0 and guard.check_weights(critic.w, N_RULES)):
                status = "fallback"
            else:
                status = "saturated" if clipped else "ok"
        else:
            status = "fallback"
        self._prev_intention = intention
        self.inputs.predict(ad + a2)
        cstate = critic_state(m.stamp_ns, self.joint_index, critic.w, critic.value * self._j0, critic.residual,
                              critic.labels)
        return build_output(m.stamp_ns, self.joint_index, self._gamma, u, q, dq, ad + a2, u2, status, cstate,
                            {"e": e, "de": de, "u1": u1, "u2": u2})
