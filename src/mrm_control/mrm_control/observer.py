"""Nominal-model joint state observer (an α-β filter driven by the compensated model).

With the compensator cancelling the modelled dynamics, the joint follows the nominal
model q̈ ≈ q̈_d + a_2 (a_2 = g û_2). The observer predicts with that acceleration and
corrects with the (quantised) encoder position only:

    q⁻ = q̂ + T v̂ + ½T² a,   v⁻ = v̂ + T a
    q̂ = q⁻ + α (q_m − q⁻),   v̂ = v⁻ + (β/T)(q_m − q⁻)

α = 1 − r², β = (1 − r)², r = e^(−ω_o T): both observer poles at z = r (critically damped,
bandwidth ω_o). Unmodelled acceleration (friction-estimate error, human force not in the
delayed τ_s) biases v̂ by ~ d/ω_o; it is a departure from the paper (which uses q̇ as
measured) to cut the velocity-noise chattering of high-gain feedback. See docs/algorithm.md.
"""

from __future__ import annotations

import math


class NominalObserver:
    """α-β observer of (q, q̇) of one joint.

    Args:
        bandwidth_hz: ω_o/2π [Hz] (> 0).
        period_s: control period T [s].
    """

    __slots__ = ("alpha", "beta_t", "period_s", "q", "v", "_ready")

    def __init__(self, bandwidth_hz: float, period_s: float) -> None:
        r = math.exp(-2.0 * math.pi * bandwidth_hz * period_s)
        self.alpha = 1.0 - r * r
        self.beta_t = (1.0 - r) ** 2 / period_s
        self.period_s = period_s
        self.q = 0.0
        self.v = 0.0
        self._ready = False

    def reset(self) -> None:
        self._ready = False

    def correct(self, position: float, velocity: float) -> tuple[float, float]:
        """Fuse this cycle's measurement; returns (q̂, q̂̇) [rad, rad/s]. Starts at the measurement."""
        if not self._ready:
            self.q, self.v, self._ready = position, velocity, True
            return position, velocity
        innovation = position - self.q
        self.q += self.alpha * innovation
        self.v += self.beta_t * innovation
        return self.q, self.v

    def predict(self, acceleration: float) -> None:
        """Propagate to the next cycle with the nominal acceleration [rad/s²] applied over [t_k, t_k+T)."""
        if not (self._ready and math.isfinite(acceleration)):
            return
        T = self.period_s
        self.q += T * self.v + 0.5 * T * T * acceleration
        self.v += T * acceleration
