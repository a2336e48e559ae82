"""The model-based compensator u_i1 of eq. (24) with the *estimated* joint parameters.

Joint model (eq. 1, motor side): I_m γ q̈ + τ_s/γ + f_r(q̇) + I_c = u. The compensator is

    u_i1 = f̂_b q̇_d + (f̂_s e^(−f̂_τ q̇_d²) + f̂_c) sgn_ε(q̇_d) + g⁻¹ q̈_d + k_τ τ̄_s/γ + Î_c

with these documented departures from the literal eq. (24):

* The Stribeck exponent is f̂_τ (the paper prints f̂_ir / f̂_ic: a typo).
* Friction uses the *desired* velocity q̇_d = q̂̇_i and a smoothed sign
  sgn_ε(v) = tanh(v/ε): sgn(q̇) of the measured velocity gave 7.4 mrad peaks and torque
  spikes (paper-notes).
* τ̄_s is the measured (one-period-old) sensor torque through a first-order low-pass
  and a gain k_τ ≤ 1: the raw delayed feed-forward rings at 40-60 Hz after reversals.
* Î_c = I_m Σ_j D̂_j q̈_j + I_m Σ_{k<j<i} Θ̂_kj q̇_k q̇_j is the coupling estimate (eq. 4) from the
  neighbours' player states of the previous cycle; eq. (24) has no coupling term.

All torques are motor side [N·m].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from mrm_common.errors import ParameterError
from mrm_common.signals import PlayerState


@dataclass(frozen=True)
class JointEstimate:
    """What player i knows (estimates) of its own module and of the chain.

    Attributes:
        joint_index: i, 1-based; n_joints: n.
        gear_ratio: γ_i; rotor_inertia: I_m [kg·m²].
        friction_viscous: f̂_b [N·m·s/rad]; friction_coulomb: f̂_c [N·m];
        friction_static: f̂_s [N·m]; friction_stribeck: f̂_τ [s²/rad²] (motor-side torques,
            joint-side velocity, as eq. 2).
        motor_torque_limit: |u_i| bound [N·m] (module limit × effort scale).
        coupling_d: ``{j: D̂^i_j}`` for j < i.
        coupling_theta: ``{(k, j): Θ̂^i_kj}`` for k < j < i.
        chain_g: g_m = 1/(I_m γ)_m of every joint m = 1..n (neighbour costs).
        torque_sensor_gain, torque_sensor_offset: the τ_s sensor's believed calibration, reading =
            gain·τ_s + offset [N·m] (1, 0 unless the oracle ``controller.model: true`` knows better).
        velocity_limit: the module's output-side velocity limit [rad/s] (the factory sets it).
    """

    joint_index: int
    n_joints: int
    gear_ratio: float
    rotor_inertia: float
    friction_viscous: float
    friction_coulomb: float
    friction_static: float
    friction_stribeck: float
    motor_torque_limit: float
    coupling_d: Mapping[int, float] = field(default_factory=dict)
    coupling_theta: Mapping[tuple[int, int], float] = field(default_factory=dict)
    chain_g: tuple[float, ...] = ()
    torque_sensor_gain: float = 1.0
    torque_sensor_offset: float = 0.0
    velocity_limit: float = 3.0

    def __post_init__(self) -> None:
        for name in ("gear_ratio", "rotor_inertia", "motor_torque_limit", "torque_sensor_gain", "velocity_limit"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ParameterError(name, f"joint {self.joint_index}: must be positive and finite, got {v!r}")
        for name in ("friction_viscous", "friction_coulomb", "friction_static", "friction_stribeck"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ParameterError(name, f"joint {self.joint_index}: must be >= 0 and finite, got {v!r}")
        if not 1 <= self.joint_index <= self.n_joints:
            raise ParameterError("joint_index", f"must be in 1..{self.n_joints}, got {self.joint_index}")

    @property
    def g(self) -> float:
        """g_i = 1/(I_m γ) [1/(kg·m²)] (eq. 5)."""
        return 1.0 / (self.rotor_inertia * self.gear_ratio)

    def g_of(self, m: int) -> float:
        """g_m of joint m (own g if the chain is not given)."""
        return self.chain_g[m - 1] if self.chain_g else self.g


def friction_estimate(est: JointEstimate, velocity: float, sign_velocity: float) -> float:
    """f̂_r of eq. (2) without the unknown terms: f̂_b v + (f̂_s e^(−f̂_τ v²) + f̂_c) tanh(v/ε) [N·m]."""
    smooth_sign = math.tanh(velocity / sign_velocity) if sign_velocity > 0.0 else math.copysign(1.0, velocity) * (velocity != 0.0)
    return (est.friction_viscous * velocity
            + (est.friction_static * math.exp(-est.friction_stribeck * velocity * velocity) + est.friction_coulomb)
            * smooth_sign)


class Compensator:
    """u_i1 of eq. (24) plus the coupling estimate (stateful only for the τ_s filter).

    Args:
        est: the joint estimate.
        period_s: control period T [s].
        sign_velocity: ε of the smoothed sign [rad/s].
        tau_s_gain: k_τ ∈ [0, 1], fraction of τ_s/γ fed forward.
        tau_s_filter_hz: low-pass corner of τ_s (0 = unfiltered).
        coupling: use Î_c from the neighbours.
        acceleration_filter_hz: low-pass corner on the inertia + coupling feed-forward g⁻¹q̈_d + Î_c (0 = none).
        friction_velocity_filter_hz: corner of the lag-compensated low-pass on q̇_d for friction (0 = none).
    """

    def __init__(self, est: JointEstimate, period_s: float, sign_velocity: float = 0.01,
                 tau_s_gain: float = 1.0, tau_s_filter_hz: float = 0.0, coupling: bool = True,
                 acceleration_filter_hz: float = 0.0, friction_velocity_filter_hz: float = 0.0) -> None:
        self.est = est
        self.sign_velocity = sign_velocity
        self.tau_s_gain = tau_s_gain
        self.coupling = coupling
        self._alpha = 1.0 if tau_s_filter_hz <= 0.0 else 1.0 - math.exp(-2.0 * math.pi * tau_s_filter_hz * period_s)
        self._tau_f: float | None = None
        self._beta = (1.0 if acceleration_filter_hz <= 0.0
                      else 1.0 - math.exp(-2.0 * math.pi * acceleration_filter_hz * period_s))
        self._acc_f: float | None = None
        self._gamma_v = (1.0 if friction_velocity_filter_hz <= 0.0
                         else 1.0 - math.exp(-2.0 * math.pi * friction_velocity_filter_hz * period_s))
        self._tau_v = 0.0 if friction_velocity_filter_hz <= 0.0 else 1.0 / (2.0 * math.pi * friction_velocity_filter_hz)
        self._vel_f: float | None = None
        self._vacc_f = 0.0
        self._inv_g = 1.0 / est.g
        self.last_velocity = 0.0   # friction velocity v_f of the last call [rad/s]
        self.last_sensor = 0.0     # τ_s feed-forward of the last call [N·m, motor side]

    def reset(self) -> None:
        self._tau_f = None
        self._acc_f = None
        self._vel_f = None

    def coupling_estimate(self, neighbours: Mapping[int, PlayerState]) -> float:
        """Î_c [N·m] from the neighbours' q̇_j, q̈_j (missing neighbours contribute nothing)."""
        if not self.coupling:
            return 0.0
        est = self.est
        total = 0.0
        for j, d in est.coupling_d.items():
            st = neighbours.get(j)
            if st is not None:
                total += d * st.acceleration
        for (k, j), th in est.coupling_theta.items():
            sk, sj = neighbours.get(k), neighbours.get(j)
            if sk is not None and sj is not None:
                total += th * sk.velocity * sj.velocity
        return est.rotor_inertia * total

    def friction_velocity(self, qd_dot: float, qd_ddot: float) -> float:
        """q̇_d for the friction feed-forward: low-passed, with its first-order lag put back.

        v_f = LP(q̇_d) + τ LP(q̈_d), τ = 1/ω_c, which equals q̇_d to first order in ω/ω_c but
        removes the estimator's velocity noise that the steep smoothed sign would turn into
        torque chattering at every reversal.
        """
        if self._gamma_v >= 1.0:
            return qd_dot
        if self._vel_f is None:
            self._vel_f, self._vacc_f = qd_dot, qd_ddot
        else:
            self._vel_f += self._gamma_v * (qd_dot - self._vel_f)
            self._vacc_f += self._gamma_v * (qd_ddot - self._vacc_f)
        return self._vel_f + self._tau_v * self._vacc_f

    def filtered_tau_s(self, tau_s: float) -> float:
        """Low-passed sensor torque τ̄_s [N·m] (link side), the believed calibration removed."""
        est = self.est
        if est.torque_sensor_offset != 0.0 or est.torque_sensor_gain != 1.0:
            tau_s = (tau_s - est.torque_sensor_offset) / est.torque_sensor_gain
        if self._tau_f is None:
            self._tau_f = tau_s
        else:
            self._tau_f += self._alpha * (tau_s - self._tau_f)
        return self._tau_f

    def __call__(self, qd_dot: float, qd_ddot: float, tau_s: float, neighbours: Mapping[int, PlayerState]) -> float:
        """u_i1 [N·m, motor side].

        Args:
            qd_dot, qd_ddot: desired velocity q̂̇_i [rad/s] and acceleration q̂̈_i [rad/s²].
            tau_s: measured link-side joint torque [N·m].
            neighbours: the neighbours' player states (k−1).
        """
        self.last_velocity = v = self.friction_velocity(qd_dot, qd_ddot)
        fr = friction_estimate(self.est, v, self.sign_velocity)
        # the inertia and coupling feed-forwards act on estimated accelerations (noisy): one low-pass
        acc_ff = self._inv_g * qd_ddot + self.coupling_estimate(neighbours)
        if self._acc_f is None:
            self._acc_f = acc_ff
        else:
            self._acc_f += self._beta * (acc_ff - self._acc_f)
        sensor = self.tau_s_gain * self.filtered_tau_s(tau_s) / self.est.gear_ratio if self.tau_s_gain > 0.0 else 0.0
        self.last_sensor = sensor
        return fr + self._acc_f + sensor

    @property
    def last_acceleration_feedforward(self) -> float:
        """The inertia + coupling feed-forward of the last call [N·m, motor side] (0 before any)."""
        return self._acc_f or 0.0
