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
* a divergence guard (:mod:`mrm_control.guard`) latches a fallback to PD + compensator;
* measured data (issue 10): a window identifier (:mod:`mrm_control.identifier`) fits, from the
  measured error positions, the error acceleration the plant adds to the model as θᵀΦ over the
  mismatch features (:mod:`mrm_control.mismatch_features`: friction-regime rules, feed-forward
  terms); the policy cancels it (a₂ = a_fb − θᵀΦ, the stationarity ∂H/∂u = 0 of the Hamiltonian on
  the measured dynamics) and the critic's residual uses the realised error acceleration
  a_fb + (window discrepancy) instead of the nominal one (docs/algorithm.md, D9).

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
from mrm_control.critic import CostDesign
from mrm_control.fuzzy import N_RULES, FuzzyQuadraticBasis, quadratic_weights
from mrm_control.identifier import WindowIdentifier
from mrm_control.mismatch_features import N_MISMATCH, MismatchFeatures
from mrm_control.player_common import (design_bandwidth, COMPENSATOR_PARAMS, DESIGN_PARAMS, JointInput, LearningPlayer, build_output,
                                       check_params, critic_state, safe_output, saturate)
from mrm_control.rule_critic import RuleCritic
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
    "mismatch_bound": Field("float", default=1.0, low=0.0, high=10.0,
                            doc="|θ_j| <= this: bound on each model term's relative error (Remark 1; 0 = no mismatch learning)"),
    "critic_error_model": Field("str", default="identified", choices=("identified", "measured"),
                                doc="ë in the critic's residual: the identified model a + θᵀΦ, or that plus the measured "
                                    "window discrepancy"),
    "identifier_window_s": Field("float", default=0.0, low=0.0, high=1.0,
                                 doc="window of the measured-data identifier [s] (0 = the error loop's settling time 4/(ζω_n))"),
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
        weights: initial critic weights (default: ``initial_weight_scale`` × nominal optimum), optionally
            followed by the 8 mismatch weights θ (the layout of :attr:`weights`; default θ = 0).

    Raises:
        ParameterError: a parameter is unknown or out of range (the key is named).
    """

    name = "fuzzy_nzsg"
    PARAMS = PARAMS

    def __init__(self, est: JointEstimate, params: Mapping | None, period_s: float,
                 neighbours: tuple[int, ...] | None = None, weights: list[float] | None = None) -> None:
        p = design_bandwidth(check_params(self.name, params, PARAMS), period_s)
        self.params = p
        self.est = est
        self.joint_index = est.joint_index
        self.neighbours = tuple(neighbours) if neighbours is not None else tuple(
            m for m in range(1, est.n_joints + 1) if m != est.joint_index)
        self._slot = {m: s for s, m in enumerate(self.neighbours)}
        self._g_of = {m: est.g_of(m) for m in self.neighbours}
        self.period_s = period_s
        d = CostDesign(p["bandwidth_rad_s"], p["damping_ratio"], p["neighbour_cost_weight"],
                       p["mf_position_range_rad"], p["mf_velocity_range_rad_s"])
        self._use_design(d, est)
        self._rho_r = d.neighbour_weight * d.r / d.j0
        self._rate = p["learning_rate"] * period_s
        self._blended = p["policy_gradient"] == "blended"
        self._measured_residual = p["critic_error_model"] == "measured"
        self.optimum = quadratic_weights(*d.own_weights(), N_RULES) + list(d.neighbour_weights()) * len(self.neighbours)
        if weights is None:
            weights = [p["initial_weight_scale"] * w for w in self.optimum]
        theta = None
        if len(weights) == len(self.optimum) + N_MISMATCH:  # critic + mismatch weights (see :attr:`weights`)
            weights, theta = list(weights[:len(self.optimum)]), [float(x) for x in weights[len(self.optimum):]]
        self.critic = RuleCritic(FuzzyQuadraticBasis, len(self.neighbours), weights)
        if p["admissible_floor"] > 0.0:
            for k in range(N_RULES):
                for j in (1, 2):
                    self.critic.floors[3 * k + j] = p["admissible_floor"] * self.optimum[3 * k + j]
        self.compensator = Compensator(est, period_s, p["friction_sign_velocity_rad_s"], p["tau_s_feedforward_gain"],
                                       p["tau_s_filter_hz"], p["coupling_compensation"],
                                       p["acceleration_filter_hz"], p["friction_velocity_filter_hz"])
        self.guard = self._make_guard(p, self.optimum)
        self.guard.check_weights(self.critic.w, N_RULES)
        self.inputs = JointInput(est.joint_index, p["velocity_observer_hz"], period_s, p["intention_extrapolation"])
        self.features = MismatchFeatures(est, p["friction_sign_velocity_rad_s"])
        self.identifier = self._make_identifier(p, d, period_s, self.features.reference_acceleration)
        if theta is not None:
            self.identifier.theta = theta
        self._labels = self.critic.labels + (("mismatch", N_MISMATCH),)
        self._cycles = 0
        self._prev_intention: IntentionSample | None = None

    @staticmethod
    def _make_identifier(p: Mapping, d: CostDesign, period_s: float, reference_acc: float) -> WindowIdentifier:
        """The measured-data identifier: window 4/(ζω_n) (the error loop's 2 % settling time) unless
        given, rate α T, bound ±``mismatch_bound``, regularisation Ψ_ref = T_w × the modelled
        breakaway acceleration g(f̂_c + f̂_s) (or the design's k_p E if the model has no friction)."""
        tw = p["identifier_window_s"] or 4.0 / (d.damping * d.bandwidth)
        n = max(2, int(round(tw / period_s)))
        tw = n * period_s
        a_ref = reference_acc if reference_acc > 0.0 else d.gains[0] * d.e_range
        b = p["mismatch_bound"]
        return WindowIdentifier(n, period_s, p["learning_rate"] * period_s if b > 0.0 else 0.0, tw * a_ref,
                                [-b] * N_MISMATCH, [b] * N_MISMATCH)

    # -- JointPlayer -------------------------------------------------------------------------
    def reset(self) -> None:
        self.inputs.reset()
        self.compensator.reset()
        self.identifier.reset()
        self._cycles = 0
        self._prev_intention = None
        # a latched trip is re-evaluated on the kept weights: bad weights trip again at once
        self.guard.clear()
        self.guard.check_weights(self.critic.w, N_RULES)
        self.guard.check_learning(self.critic.w, 0.0, 0.0)

    @property
    def labels(self) -> tuple[tuple[str, int], ...]:
        """The blocks of :attr:`weights` (label, size), as the ``critic`` message names them."""
        return self._labels

    @property
    def weights(self) -> list[float]:
        """Everything learned: the critic's Ŵ, then the mismatch weights θ."""
        return self.critic.w + self.identifier.theta

    def save_weights(self, path: Path) -> None:
        save_joint_weights(path, self.joint_index, self.weights, self._labels, self.meta)

    def load_weights(self, path: Path) -> None:
        n = len(self.critic.w)
        w = load_joint_weights(path, self.joint_index, n + N_MISMATCH, self.meta)
        self.critic.w, self.identifier.theta = w[:n], w[n:]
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
            comp = self.compensator
            phi = self.features(comp.last_velocity, comp.last_acceleration_feedforward, comp.last_sensor)
            ident = self.identifier
            discrepancy = ident.observe(e)          # measured: what the plant did over the last window
            bias = 0.0
            for t, f in zip(ident.theta, phi):
                bias += t * f                       # identified error acceleration θᵀΦ [rad/s²]
            a2 = -self._policy_scale * critic.policy_gradient(s1, s2, self._blended) - bias
        else:
            a2 = -(self._kp * e + self._kd * de)
            bias = discrepancy = 0.0
        u, clipped = saturate(u1 + a2 / g, self._limit)
        u2 = u - u1
        a2 = g * u2
        if learning:
            ident.push([a2] + phi)
            v = a2 + bias                           # realised feedback acceleration (model + identified part)
            nb = []
            cost_nb = 0.0
            prev = self._prev_intention
            if neighbour_states and prev is not None:  # the intention the neighbours used at k−1 (NaN: none yet)
                prev_q, prev_v, prev_a = prev.position.tolist(), prev.velocity.tolist(), prev.acceleration.tolist()
            desired = self.inputs.desired
            for j, st in neighbour_states.items():
                slot = self._slot.get(j)
                if slot is None:
                    continue
                qj = vj = math.nan
                if prev is not None:  # the reference the neighbour tracked at its stamp (D10)
                    qj, vj, _ = desired.carry(prev_q[j - 1], prev_v[j - 1], prev_a[j - 1], st.stamp_ns - prev.stamp_ns)
                aj = self._g_of[j] * st.u2
                ej, dej = st.position - qj, st.velocity - vj
                if not (math.isfinite(ej) and math.isfinite(dej) and math.isfinite(aj)):
                    continue
                cost_nb += aj * aj
                nb.append((slot, ej / E, dej / V, dej / E, aj / V))
            utility = self._qe * e * e + self._qv * de * de + (self._r / self._j0) * v * v + self._rho_r * cost_nb
            res = critic.learn(de / E, (v + discrepancy if self._measured_residual else v) / V, utility, nb,
                               self._rate)
            self._cycles += 1
            if guard.check_learning(critic.w, critic.value, res) or (
                    self._cycles % _ADMISSIBILITY_EVERY == 0 and guard.check_weights(critic.w, N_RULES)):
                status = "fallback"
            else:
                status = "saturated" if clipped else "ok"
        else:
            v = a2
            status = "fallback"
        self._prev_intention = intention
        self.inputs.predict(ad + v)
        cstate = critic_state(m.stamp_ns, self.joint_index, self.weights, critic.value * self._j0, critic.residual,
                              self._labels)
        return build_output(m.stamp_ns, self.joint_index, self._gamma, u, q, dq, ad + v, v / g, status, cstate,
                            {"e": e, "de": de, "u1": u1, "u2": u2, "bias": bias, "discrepancy": discrepancy})
