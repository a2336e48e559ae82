"""ForceLoopBound: the intention estimator's force-loop gain bounded for the human present (ROS-free).

docs/algorithm.md E11. Every newton on the handle moves the estimator's offset at α_A m/s and the
players turn that rate into acceleration, so the loop force → ẑ_Hd → robot → human → force crosses
over near ω_c = k_f·C_H, with k_f = α_A ω_n²/ω_z (ω_z the loop's zero: the players' PD zero
ω_d = ω_n/(2ζ), or the lead's ω_i of E10) and C_H the human's damping (E4). Against a loop delay τ
(the command's transport, the zero-order hold, the residual-rate filter) it rings once ω_c τ passes
≈ 1.6-1.9 rad (measured, E11). The human's damping is not known to the robot: it is identified
online from what the robot's own motion does to the force,

    Ĉ = −⟨HP(f) HP(ż)⟩ / ⟨HP(ż)²⟩   per Cartesian axis, HP a first-order high-pass at ``highpass_hz``,
                                      ⟨·⟩ an exponential average over ``window_s``,

above the handshake's band, where the human's intention has no content and the force answers the
handle's velocity through C_H (its stiffness term is in quadrature and averages out). The gain is
then scaled by s = min(1, κ / (k_f Ĉ τ)), κ = ``phase_budget_rad``: unchanged where the loop has the
margin, lowered for a more damped human or a longer delay. The estimate is biased low where the
robot's motion has little content above the handshake (sensor noise in ż): the bound then does not
act — and a loop that starts to ring excites exactly that band, which makes the estimate right.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


class ForceLoopBound:
    """Online Ĉ_H per axis and the gain scale of the estimator's force path.

    Args:
        period_s: control period T [s].
        gain_per_damping: k_f [rad/s per N·s/m] at scale 1 (ω_c = k_f C_H).
        delay_s: the loop's delay τ [s].
        phase_budget_rad: κ, the largest ω_c τ allowed [rad].
        highpass_hz: corner of the first-order high-passes [Hz].
        window_s: averaging window of the identification [s].
        axes: the Cartesian axes (0 = x, 1 = y, 2 = z) identified; the scale follows the largest Ĉ.
    """

    _x: list[list[float]]
    _y: list[list[float]]
    _sxy: list[float]
    _sxx: list[float]
    _started: bool
    damping: list[float]
    scale: float

    def __init__(self, period_s: float, gain_per_damping: float, delay_s: float, phase_budget_rad: float = 1.2,
                 highpass_hz: float = 10.0, window_s: float = 0.2, axes: Sequence[int] = (0, 1, 2)) -> None:
        for name, v in (("period_s", period_s), ("gain_per_damping", gain_per_damping), ("delay_s", delay_s),
                        ("phase_budget_rad", phase_budget_rad), ("highpass_hz", highpass_hz), ("window_s", window_s)):
            if not (v > 0.0 and math.isfinite(v)):
                raise ValueError(f"ForceLoopBound: {name} must be > 0 and finite, got {v!r}")
        if not window_s > period_s:
            raise ValueError(f"ForceLoopBound: window_s ({window_s}) must exceed the period ({period_s})")
        self.axes = tuple(axes)
        self._limit = phase_budget_rad / (gain_per_damping * delay_s)   # the largest k_f-scale × Ĉ allowed [N·s/m]
        self._a_hp = math.exp(-2.0 * math.pi * highpass_hz * period_s)
        self._a_avg = period_s / window_s
        self.reset()

    @property
    def damping_limit(self) -> float:
        """The human damping above which the gain is lowered [N·s/m] (κ / (k_f τ))."""
        return self._limit

    def update(self, force: Sequence[float], handle_velocity: Sequence[float]) -> float:
        """One sample: f [N] and ż [m/s] in base_link; returns the gain scale s (finite inputs only)."""
        a, w = self._a_hp, self._a_avg
        if not self._started:   # start the high-passes at rest on the first sample (no step into them)
            self._x = [[force[ax], handle_velocity[ax]] for ax in self.axes]
            self._started = True
        c_max = 0.0
        for i, ax in enumerate(self.axes):
            xs, ys = self._x[i], self._y[i]
            fa, va = force[ax], handle_velocity[ax]
            hf = ys[0] = a * (ys[0] + fa - xs[0])
            hv = ys[1] = a * (ys[1] + va - xs[1])
            xs[0], xs[1] = fa, va
            self._sxy[i] += w * (hf * hv - self._sxy[i])
            self._sxx[i] += w * (hv * hv - self._sxx[i])
            c = -self._sxy[i] / self._sxx[i] if self._sxx[i] > 0.0 else 0.0
            c = c if c > 0.0 else 0.0
            self.damping[i] = c
            c_max = c if c > c_max else c_max
        self.scale = 1.0 if c_max <= self._limit else self._limit / c_max
        return self.scale

    def reset(self) -> None:
        """Forget the identification (a new run)."""
        n = len(self.axes)
        self._x = [[0.0, 0.0] for _ in range(n)]   # per axis: previous f [N], ż [m/s]
        self._y = [[0.0, 0.0] for _ in range(n)]   # per axis: high-passed f, ż
        self._sxy = [0.0] * n
        self._sxx = [0.0] * n
        self._started = False
        self.damping = [0.0] * n
        """Ĉ per identified axis [N·s/m] (0 until the robot's motion excites the band)."""
        self.scale = 1.0
        """The current gain scale s ∈ (0, 1]."""


def force_loop_bound(params, period_s: float, axes: Sequence[int]) -> ForceLoopBound | None:
    """The bound of an intention estimator with ``params`` (its validated ``PARAMS``), or None when off
    (``force_loop_delay_periods`` 0, or the players' ω_n / ω_d not given).

    k_f = α_A ω_n²/ω_z (ω_z = the lead's ω_i if on, else ω_d = ω_n/(2ζ), i.e. 2ζω_n α_A); τ = the loop's delay
    outside the estimator plus the lag of its residual-rate path (first-order low-pass: (1 − a)/a periods,
    the critically damped filter: 2/ω)."""
    delay, wn, wd = params["force_loop_delay_periods"], params["pd_bandwidth_rad_s"], params["pd_zero_rad_s"]
    alpha = params["learning_rate"]
    if not (delay > 0.0 and wn > 0.0 and wd > 0.0 and alpha > 0.0):
        return None
    wz = params["lead_zero_rad_s"] or wd
    if params["residual_derivative"] == "difference":
        fc = params["residual_rate_filter_hz"]
        a = 1.0 - math.exp(-2.0 * math.pi * fc * period_s) if fc > 0.0 else 1.0
        lag_s = (1.0 - a) / a * period_s
    else:
        lag_s = 2.0 / (2.0 * math.pi * params["filter_bandwidth_hz"])
    return ForceLoopBound(period_s, alpha * wn * wn / wz, delay * period_s + lag_s, params["force_loop_phase_rad"],
                          params["damping_id_highpass_hz"], params["damping_id_window_s"], axes)
