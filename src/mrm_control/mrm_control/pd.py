"""Baselines `pd` and `pd_comp` (PD + the eq. 24 compensator), with the nominal LQR gains.

u = sat(u1 − (k_p e + k_d ė)/g), k_p = ω_n², k_d = 2ζω_n [acceleration gains]: the same loop
the fuzzy critic starts from at its nominal optimum, so differences come from learning.
``pd`` has u1 = 0 (no friction, inertia, τ_s or coupling feed-forward).
"""

from __future__ import annotations

from collections.abc import Mapping

from mrm_common.signals import ControlOutput, IntentionSample, JointMeasurement, PlayerState
from mrm_control.base import JointPlayer
from mrm_control.compensator import Compensator, JointEstimate
from mrm_control.critic import CostDesign
from mrm_control.player_common import (design_bandwidth, COMPENSATOR_PARAMS, DESIGN_PARAMS, JointInput, build_output, check_params,
                                       safe_output, saturate)


class PdPlayer(JointPlayer):
    """PD on the intention error; ``with_compensator`` adds u_i1 of eq. (24)."""

    name = "pd"
    PARAMS = dict(DESIGN_PARAMS)
    with_compensator = False

    def __init__(self, est: JointEstimate, params: Mapping | None, period_s: float,
                 neighbours: tuple[int, ...] | None = None) -> None:
        p = design_bandwidth(check_params(self.name, params, self.PARAMS), period_s)
        self.params = p
        self.est = est
        self.joint_index = est.joint_index
        default_nb = tuple(m for m in range(1, est.n_joints + 1) if m != est.joint_index) if self.with_compensator else ()
        self.neighbours = tuple(neighbours) if neighbours is not None else default_nb
        design = CostDesign(p["bandwidth_rad_s"], p["damping_ratio"], 0.0, 1.0, 1.0)
        self._kp, self._kd = design.gains
        self._g = est.g
        self._gamma = est.gear_ratio
        self._limit = est.motor_torque_limit
        self.compensator = (Compensator(est, period_s, p["friction_sign_velocity_rad_s"], p["tau_s_feedforward_gain"],
                                        p["tau_s_filter_hz"], p["coupling_compensation"],
                                       p["acceleration_filter_hz"], p["friction_velocity_filter_hz"])
                            if self.with_compensator else None)
        self.inputs = JointInput(est.joint_index, p.get("velocity_observer_hz", 0.0), period_s,
                                 p["intention_extrapolation"])

    def reset(self) -> None:
        self.inputs.reset()
        if self.compensator is not None:
            self.compensator.reset()

    def update(self, measurement: JointMeasurement, intention: IntentionSample | None,
               neighbour_states: Mapping[int, PlayerState]) -> ControlOutput:
        m = measurement
        read = self.inputs.read(m, intention)
        if read is None:
            return safe_output(m.stamp_ns, self.joint_index, self._gamma, m.velocity, self._kd / self._g, self._limit,
                               m.position)
        q, dq, tau, qd, vd, ad = read
        e, de = q - qd, dq - vd
        u1 = self.compensator(vd, ad, tau, neighbour_states) if self.compensator is not None else 0.0
        a2 = -(self._kp * e + self._kd * de)
        u, clipped = saturate(u1 + a2 / self._g, self._limit)
        u2 = u - u1
        self.inputs.predict(ad + self._g * u2)
        return build_output(m.stamp_ns, self.joint_index, self._gamma, u, q, dq, ad + self._g * u2, u2,
                            "saturated" if clipped else "ok", None, {"e": e, "de": de, "u1": u1, "u2": u2})


class PdCompPlayer(PdPlayer):
    """PD + the compensator of eq. (24) (same compensator as ``fuzzy_nzsg``)."""

    name = "pd_comp"
    PARAMS = {**DESIGN_PARAMS, **COMPENSATOR_PARAMS}
    with_compensator = True
