"""What the robot actually did: a window identifier of one joint's error dynamics from measured data.

The critic's error model is the double integrator ë = a (a = g û₂, the commanded error
acceleration; what the compensator of eq. 24 leaves if the model is right). The plant realises

    ë = a + θᵀ Φ(t),

where Φ is a regressor of the model terms that can be wrong (:mod:`mrm_control.mismatch_features`)
and θ their relative errors (zero on a perfect model). (An error β of the input gain, ë = β a, is
not identified: in closed loop a ≈ −θᵀΦ/β is collinear with Φ, so β and θ cannot be separated
from the handshake; the inertia error is learned through the exogenous q̈_d feed-forward term.) Over a window of N periods, with a_j held
over [t_j, t_{j+1}) (zero-order hold), the second difference of the *measured* error position is
exactly the trapezoidal sum of the realised accelerations:

    y_k = (e_k − e_{k−1} − e_{k−N} + e_{k−N−1}) / T = T Σ_{j=k−N−1}^{k−1} c_j (a_j + θᵀΦ_j),

c_j = ½ at both ends, 1 inside. So y_k − T Σ c_j a_j = θᵀ Ψ_k with Ψ_k = T Σ c_j Φ_j: a
linear regression in θ that needs neither a measured ë nor a velocity filter, only the
encoder and the intention (the integral-reinforcement idea: an integral over a window instead of a
derivative). Every cycle one normalised (NLMS) step with projection onto the bounds:

    θ ← Π[θ + μ ε Ψ / (Ψ_ref² + ΨᵀΨ)],   ε = y − T Σ c a − θᵀΨ,   μ = α T.

ε / (N T) is the mean discrepancy over the window between the measured error acceleration and the
identified model [rad/s²] (:attr:`WindowIdentifier.discrepancy`). Plain Python floats (p ≤ 10).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mrm_common.errors import ParameterError


class WindowIdentifier:
    """θ of ë = a + θᵀΦ from sliding windows of measured error positions.

    Args:
        window: N, periods per window (>= 2).
        period_s: T [s].
        rate: μ = α T per cycle (0 = identify nothing; the discrepancy is still computed).
        reference: Ψ_ref [rad/s] — a window whose regressor is smaller than this learns at less than
            half the rate (the regularisation of the normalised step).
        lower, upper: projection bounds of θ, one per regressor component.
    """

    __slots__ = ("n", "period_s", "rate", "ref2", "lower", "upper", "theta", "_e", "_rows", "_sum", "_head",
                 "_count", "discrepancy", "_inv_window")

    def __init__(self, window: int, period_s: float, rate: float, reference: float,
                 lower: Sequence[float], upper: Sequence[float]) -> None:
        if window < 2:
            raise ParameterError("identifier window", f"must be >= 2 periods, got {window}")
        if len(lower) != len(upper) or any(lo > hi for lo, hi in zip(lower, upper)):
            raise ParameterError("identifier bounds", f"need lower <= upper of equal length, got {lower}, {upper}")
        if not (reference > 0.0 and math.isfinite(reference)):
            raise ParameterError("identifier reference", f"must be > 0, got {reference}")
        self.n = int(window)
        self.period_s = float(period_s)
        self.rate = float(rate)
        self.ref2 = float(reference) ** 2
        self.lower = [float(x) for x in lower]
        self.upper = [float(x) for x in upper]
        self.theta = [0.0] * len(self.lower)
        self._inv_window = 1.0 / (self.n * self.period_s)
        self.reset()

    @property
    def size(self) -> int:
        return len(self.theta)

    def reset(self) -> None:
        """Forget the measurement history (θ is kept)."""
        p = len(self.theta)
        self._e: list[float] = [0.0] * (self.n + 2)      # e_k … e_{k−N−1}, ring
        self._rows: list[list[float]] = [[0.0] * (p + 1) for _ in range(self.n + 2)]
        self._sum = [0.0] * (p + 1)                       # Σ of the last N+1 rows (a_j, Φ_j)
        self._head = 0
        self._count = 0
        self.discrepancy = 0.0

    def observe(self, e: float) -> float:
        """Take the measured error position e_k [rad]; learn once a full window is there.

        Returns the window's mean discrepancy ε/(NT) [rad/s²] (0 until the window is full).
        """
        n = self.n
        L = n + 2
        h = self._head
        self._e[h] = e
        self._count += 1
        if self._count < L:
            return 0.0
        ev = self._e
        T = self.period_s
        y = (e - ev[(h - 1) % L] - ev[(h - n) % L] + ev[(h - n - 1) % L]) / T
        first, last = self._rows[(h - n - 1) % L], self._rows[(h - 1) % L]
        psi = [T * (s - 0.5 * (a + b)) for s, a, b in zip(self._sum, first, last)]
        theta = self.theta
        eps = y - psi[0]                                  # y − TΣc a = θᵀΨ_Φ
        psi = psi[1:]
        norm = self.ref2
        for t, p in zip(theta, psi):
            eps -= t * p
            norm += p * p
        self.discrepancy = eps * self._inv_window
        if self.rate > 0.0 and math.isfinite(eps):
            step = self.rate * eps / norm
            lo, hi = self.lower, self.upper
            for i, p in enumerate(psi):
                t = theta[i] + step * p
                theta[i] = lo[i] if t < lo[i] else hi[i] if t > hi[i] else t
        return self.discrepancy

    def push(self, row: Sequence[float]) -> None:
        """Record this cycle's applied (a_k, Φ_k) [rad/s²] (held over [t_k, t_{k+1})); advances the cycle.

        Call once per :meth:`observe`. row_{k−N−1} (the next slot) leaves the sum, so after the push
        it covers k−N … k, the N+1 rows the next window needs; the slot of cycle k (row_{k−N−2},
        already out of the sum) takes row_k.
        """
        L = self.n + 2
        h = self._head
        r = [float(x) for x in row]
        s = self._sum
        self._sum = [si + (x - o) for si, x, o in zip(s, r, self._rows[(h + 1) % L])]
        self._rows[h] = r
        self._head = (h + 1) % L
