"""Discrete state-variable filters that give smooth, always-finite derivatives.

:class:`CriticalSvf` is a critically damped second-order state-variable filter,
one independent channel per joint::

    ẍ_f = ω² (u − x_f) − 2 ω ẋ_f,        H(s) = X_f/U = ω² / (s + ω)²

Its states are the filtered signal x_f and its derivative ẋ_f; the second
derivative is reported as the mean of ẍ_f over the last period, (ẋ_f,k+1 − ẋ_f,k)/T
(the instantaneous ẍ_f jumps by ω²Δu at every sample of a held input). It is
discretised exactly for a zero-order-hold input (matrix exponential of the
repeated pole −ω), so it is stable for every ω·T > 0. Low-frequency group delay of
all outputs: 2/ω [s] (e.g. 10.6 ms at 30 Hz), x_f and ẋ_f being sampled at the end
of the period and the mean ẍ_f half a period earlier.

Plain Python floats: for 1-7 channels that is faster than numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mrm_common.errors import ParameterError


class CriticalSvf:
    """Critically damped 2nd-order state-variable filter on ``n`` channels.

    Args:
        n: number of channels.
        bandwidth_hz: corner frequency f_c; ω = 2π f_c [rad/s].
        period_s: sample period T [s].

    Raises:
        ParameterError: n < 1, f_c or T not positive and finite.
    """

    __slots__ = ("n", "omega", "period_s", "_p11", "_p12", "_p21", "_p22", "_g1", "_g2", "x", "v", "a", "_primed")

    def __init__(self, n: int, bandwidth_hz: float, period_s: float) -> None:
        if n < 1:
            raise ParameterError("n", f"need at least one channel, got {n}")
        for key, val in (("bandwidth_hz", bandwidth_hz), ("period_s", period_s)):
            if not (math.isfinite(val) and val > 0.0):
                raise ParameterError(key, f"must be positive and finite, got {val!r}")
        self.n = n
        self.omega = 2.0 * math.pi * bandwidth_hz
        self.period_s = period_s
        w, t = self.omega, period_s
        e = math.exp(-w * t)
        # Φ = e^{AT}, A = [[0, 1], [−ω², −2ω]] (double eigenvalue −ω).
        self._p11 = e * (1.0 + w * t)
        self._p12 = e * t
        self._p21 = -e * w * w * t
        self._p22 = e * (1.0 - w * t)
        # Γ for a held input: (I − Φ)·[u, 0]ᵀ, since [u, 0] is the equilibrium.
        self._g1 = 1.0 - self._p11
        self._g2 = -self._p21
        self.x = [0.0] * n
        self.v = [0.0] * n
        self.a = [0.0] * n
        self._primed = False

    def reset(self, value: Sequence[float] | None = None, rate: Sequence[float] | None = None) -> None:
        """Set the state: x_f = value (default 0), ẋ_f = rate (default 0), ẍ_f = 0."""
        self.x = [float(u) for u in value] if value is not None else [0.0] * self.n
        self.v = [float(u) for u in rate] if rate is not None else [0.0] * self.n
        self.a = [0.0] * self.n
        self._primed = value is not None

    def update(self, u: Sequence[float]) -> list[float]:
        """Advance one period with input ``u`` (held over the period); return ẋ_f.

        The first call after construction (or ``reset()`` without a value)
        starts the filter at rest at ``u``, so a non-zero start gives no
        derivative spike. Afterwards ``x``, ``v``, ``a`` hold x_f, ẋ_f, ẍ_f.
        """
        if not self._primed:
            self.reset(u)
            return self.v
        p11, p12, p21, p22, g1, g2 = self._p11, self._p12, self._p21, self._p22, self._g1, self._g2
        inv_t = 1.0 / self.period_s
        x, v, a = self.x, self.v, self.a
        for i in range(self.n):
            ui = u[i]
            xi = x[i]
            vi = v[i]
            xn = p11 * xi + p12 * vi + g1 * ui
            vn = p21 * xi + p22 * vi + g2 * ui
            x[i] = xn
            v[i] = vn
            a[i] = (vn - vi) * inv_t
        return v


def svf_frequency_response(omega_signal: float, omega_filter: float) -> complex:
    """H(jω) = ω_f² / (jω + ω_f)² of :class:`CriticalSvf` (continuous-time), for tests and docs."""
    s = 1j * omega_signal
    return omega_filter**2 / (s + omega_filter) ** 2
