"""Pieces every joint player shares: parameter validation, the input stage, saturation, output."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mrm_common.errors import ParameterError
from mrm_common.schema import Field, validate
from mrm_common.signals import ControlOutput, CriticState, EffortCommand, IntentionSample, JointMeasurement, PlayerState
from mrm_control.base import JointPlayer
from mrm_control.compensator import JointEstimate
from mrm_control.critic import CostDesign
from mrm_control.guard import DivergenceGuard
from mrm_control.observer import NominalObserver

#: Parameters shared by every controller (the LQR design of the error loop).
DESIGN_PARAMS: dict[str, Field] = {
    "bandwidth_rad_s": Field("float", default=None, nullable=True, low=1.0, high=2000.0,
                             doc="ω_n of the nominal error loop [rad/s]; default min(200, 0.2/T) "
                                 "(design_bandwidth: the same delay margin at every control rate)"),
    "damping_ratio": Field("float", default=0.75, low=0.71, high=5.0,
                           doc="ζ of the nominal error loop (> 1/√2 so that Q_v >= 0)"),
    "intention_extrapolation": Field("bool", default=True,
                                     doc="track the intention at the measurement's time t_k (q̂ of t_k−1 "
                                         "extrapolated by q̂̇, q̂̈; docs/algorithm.md D10); false: q̂ as "
                                         "published (one period late). Default: on in lockstep with the handle "
                                         "sensor, off in real time and with an estimated force (factory)"),
}

#: Parameters of the eq. (24) compensator.
COMPENSATOR_PARAMS: dict[str, Field] = {
    "friction_sign_velocity_rad_s": Field("float", default=0.03, low=1e-5, high=10.0,
                                          doc="ε of the smoothed sign tanh(q̇_d/ε) [rad/s]"),
    "tau_s_feedforward_gain": Field("float", default=1.0, low=0.0, high=1.0, doc="k_τ: fraction of τ_s/γ fed forward"),
    "tau_s_filter_hz": Field("float", default=10.0, low=0.0, high=10000.0,
                             doc="low-pass corner on τ_s before feed-forward [Hz] (0 = none)"),
    "acceleration_filter_hz": Field("float", default=10.0, low=0.0, high=10000.0,
                                    doc="low-pass corner on the g⁻¹q̂̈ + Î_c feed-forward [Hz] (0 = none)"),
    "friction_velocity_filter_hz": Field("float", default=20.0, low=0.0, high=10000.0,
                                         doc="lag-compensated low-pass on q̂̇ for the friction feed-forward [Hz] (0 = none)"),
    "coupling_compensation": Field("bool", default=True, doc="add Î_c from the neighbours' states"),
    "velocity_observer_hz": Field("float", default=0.0, low=0.0, high=10000.0,
                                  doc="bandwidth of the nominal-model (q, q̇) observer [Hz] (0 = use q, q̇ as measured)"),
}


MAX_BANDWIDTH_RAD_S = 200.0
"""The nominal error loop's ω_n at 1 kHz and above [rad/s] (the design the critic starts from)."""
BANDWIDTH_TIMES_PERIOD = 0.2
"""ω_n·T of the default design: the phase a one-period transport delay plus the zero-order hold
(≈ 1.5 T) costs at crossover stays ≈ 0.3·(2ζ) rad whatever the rate. Measured (planar2, 500 Hz,
lockstep with the command applied one period late, as a late command held by the bridge is):
ω_n = 200 rad/s (ω_n·T = 0.4) gave 1.1 N force RMS against 0.07 N on time; ω_n = 100 rad/s
(ω_n·T = 0.2) 0.10 N late and 0.07 N on time, tracking 0.94 mrad; at 1 kHz ω_n = 200 (0.2) tolerates a
late period too (0.08 N)."""


def design_bandwidth(params: dict[str, Any], period_s: float) -> dict[str, Any]:
    """``params`` with ``bandwidth_rad_s`` resolved: as given, else min(200 rad/s, 0.2 / T)."""
    if params.get("bandwidth_rad_s") is None:
        params["bandwidth_rad_s"] = min(MAX_BANDWIDTH_RAD_S, BANDWIDTH_TIMES_PERIOD / period_s)
    return params


def check_params(name: str, params: Mapping[str, Any] | None, schema: Mapping[str, Field]) -> dict[str, Any]:
    """Validate controller parameters; raises ParameterError naming the key and the range."""

    def err(key: str, msg: str) -> ParameterError:
        return ParameterError(f"controller.params.{key}" if key else "controller.params", f"{msg} [{name}]")

    return validate(dict(params or {}), schema, err=err)


MAX_LEAD_PERIODS = 2
"""The intention is extrapolated at most this many periods: the contract's order gives the players
the intention of tick k−1 at tick k (one period), plus one period of slack for a tick computed with
an older one; a staler intention is the scheduler's business (docs/graph.md), not extrapolated further."""


def lead_reference(q: float, v: float, a: float, lead_ns: int, max_lead_ns: int) -> tuple[float, float, float]:
    """(q, q̇, q̈) of a reference sample carried ``lead_ns`` ahead by its Taylor expansion,
    the lead clamped to [0, ``max_lead_ns``] (:class:`DesiredTrajectory`, docs/algorithm.md D10)."""
    lead = min(lead_ns, max_lead_ns)
    if lead <= 0:
        return q, v, a
    dt = 1e-9 * lead
    return q + dt * (v + 0.5 * dt * a), v + dt * a, a


class DesiredTrajectory:
    """q_d, q̇_d, q̈_d of one joint at the measurement's time t_k (hold before the first intention).

    The intention answering sample k−1 is stamped t_k−1; the player acts at t_k. With ``extrapolate``
    the reference is its Taylor expansion to t_k, q_d = q̂ + Δt q̂̇ + ½Δt² q̂̈, q̇_d = q̂̇ + Δt q̂̈, q̈_d = q̂̈,
    Δt = t_k − t_q̂ clamped to [0, ``max_lead_s``] (docs/algorithm.md D10); without, q̂ as published.
    """

    __slots__ = ("index", "hold", "extrapolate", "max_lead_ns")

    def __init__(self, joint_index: int, extrapolate: bool = False, max_lead_s: float = 0.0) -> None:
        self.index = joint_index - 1
        self.hold: float | None = None
        self.extrapolate = bool(extrapolate)
        self.max_lead_ns = int(round(max_lead_s * 1e9))

    def reset(self) -> None:
        self.hold = None

    def __call__(self, intention: IntentionSample | None, position: float,
                 stamp_ns: int | None = None) -> tuple[float, float, float]:
        """(q_d [rad], q̇_d [rad/s], q̈_d [rad/s²]) for the measurement stamped ``stamp_ns``."""
        if self.hold is None:
            self.hold = position
        if intention is None:
            return self.hold, 0.0, 0.0
        i = self.index
        qd = float(intention.position[i])
        vd = float(intention.velocity[i])
        ad = float(intention.acceleration[i])
        if not (math.isfinite(qd) and math.isfinite(vd) and math.isfinite(ad)):
            return self.hold, 0.0, 0.0
        self.hold = qd
        if stamp_ns is None:
            return qd, vd, ad
        return self.carry(qd, vd, ad, stamp_ns - intention.stamp_ns)

    def carry(self, q: float, v: float, a: float, lead_ns: int) -> tuple[float, float, float]:
        """A sample of the intention as this stage tracks it ``lead_ns`` after its stamp: carried ahead
        (:func:`lead_reference`) with ``extrapolate``, as published without (also for a neighbour's reference)."""
        if not self.extrapolate:
            return q, v, a
        return lead_reference(q, v, a, lead_ns, self.max_lead_ns)


class JointInput:
    """Input stage of a player: measurement hygiene, the desired trajectory and the (q, q̇) observer.

    Args:
        joint_index: i, 1-based.
        observer_hz: bandwidth of the :class:`NominalObserver` [Hz] (<= 0: q, q̇ used as measured).
        period_s: control period T [s].
        extrapolate: evaluate the intention at the measurement's time (:class:`DesiredTrajectory`).
    """

    __slots__ = ("desired", "observer", "last_tau")

    def __init__(self, joint_index: int, observer_hz: float, period_s: float, extrapolate: bool = False) -> None:
        self.desired = DesiredTrajectory(joint_index, extrapolate, MAX_LEAD_PERIODS * period_s)
        self.observer = NominalObserver(observer_hz, period_s) if observer_hz > 0 else None
        self.last_tau = 0.0

    def reset(self) -> None:
        if self.observer is not None:
            self.observer.reset()
        self.desired.reset()
        self.last_tau = 0.0

    def read(self, m: JointMeasurement, intention: IntentionSample | None
             ) -> tuple[float, float, float, float, float, float] | None:
        """(q, q̇, τ_s, q_d, q̇_d, q̈_d) of this cycle, or None if q or q̇ is not finite.

        A non-finite τ_s is replaced by the last finite one; q, q̇ are the observer's
        estimates when it is on (q_d follows from the measured q before the first intention).
        """
        q, dq, tau = m.position, m.velocity, m.effort
        if not (math.isfinite(q) and math.isfinite(dq)):
            return None
        if math.isfinite(tau):
            self.last_tau = tau
        else:
            tau = self.last_tau
        qd, vd, ad = self.desired(intention, q, m.stamp_ns)
        if self.observer is not None:
            q, dq = self.observer.correct(q, dq)
        return q, dq, tau, qd, vd, ad

    def predict(self, acceleration: float) -> None:
        """Propagate the observer (if on) with this cycle's nominal acceleration [rad/s²]."""
        if self.observer is not None:
            self.observer.predict(acceleration)


class LearningPlayer(JointPlayer):
    """What the learning players (``fuzzy_nzsg``, ``actor_critic``) share: the cost design with its
    normalised constants, the divergence guard from the ``guard_*`` parameters, the weights meta line."""

    has_critic = True
    name: str
    design: CostDesign

    def _use_design(self, d: CostDesign, est: JointEstimate) -> None:
        """Keep ``d`` and the per-cycle constants: PD gains, E, V, J₀, r, policy scale J₀/(2rV),
        Q_e/J₀, Q_v/J₀, and g, γ, the motor torque limit of ``est``."""
        self.design = d
        self._kp, self._kd = d.gains
        self._E, self._V, self._j0, self._r = d.e_range, d.v_range, d.j0, d.r
        self._policy_scale = d.j0 / (2.0 * d.r * d.v_range)
        self._qe, self._qv = d.q_e / d.j0, d.q_v / d.j0
        self._g, self._gamma, self._limit = est.g, est.gear_ratio, est.motor_torque_limit

    @staticmethod
    def _make_guard(p: Mapping[str, Any], reference_weights: list[float]) -> DivergenceGuard:
        """The divergence guard from the validated ``guard_*`` parameters around ``reference_weights``."""
        return DivergenceGuard(p["guard_max_error_rad"], p["guard_max_velocity_error_rad_s"],
                               p["guard_weight_radius"], p["guard_max_residual"], reference_weights)

    @property
    def meta(self) -> str:
        """Design line stored with the weights (a load checks it)."""
        d = self.design
        return f"{self.name} E={d.e_range:.6g} V={d.v_range:.6g} wn={d.bandwidth:.6g} zeta={d.damping:.6g}"


def saturate(u: float, limit: float) -> tuple[float, bool]:
    """Clip u to ±limit; returns (u, clipped). A non-finite u becomes 0 and counts as clipped."""
    if not math.isfinite(u):
        return 0.0, True
    if u > limit:
        return limit, True
    if u < -limit:
        return -limit, True
    return u, False


def build_output(stamp_ns: int, joint_index: int, gear_ratio: float, u: float, q: float, dq: float,
                 acceleration: float, u2: float, status: str, critic: CriticState | None = None,
                 extras: dict[str, float] | None = None) -> ControlOutput:
    """Assemble the ControlOutput (effort = γ u on the joint output side)."""
    return ControlOutput(
        command=EffortCommand(stamp_ns, joint_index, gear_ratio * u),
        player_state=PlayerState(stamp_ns, joint_index, q, dq, acceleration, u2),
        critic=critic,
        motor_torque=u,
        status=status,
        extras=extras if extras is not None else {},
    )


def critic_state(stamp_ns: int, joint_index: int, weights: list[float], cost: float, residual: float,
                 labels: tuple[tuple[str, int], ...]) -> CriticState:
    return CriticState(stamp_ns, joint_index, np.array(weights), cost, residual, labels)


def safe_output(stamp_ns: int, joint_index: int, gear_ratio: float, dq: float, damping: float,
                limit: float, q: float = math.nan) -> ControlOutput:
    """Damping torque −d q̇ within limits (0 if q̇ is not finite), status ``fallback``."""
    u = -damping * dq if math.isfinite(dq) else 0.0
    u, _ = saturate(u, limit)
    return build_output(stamp_ns, joint_index, gear_ratio, u, q if math.isfinite(q) else 0.0,
                        dq if math.isfinite(dq) else 0.0, 0.0, 0.0, "fallback")
