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

    __slots__ = ("n", "period_s", "rate", "ref2", "lower", "upper", "theta", "_e", "_a", "_rows", "_sum_a", "_sum",
                 "_head", "_count", "discrepancy", "_inv_window")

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
        L = self.n + 2
        # rings of L = N + 2 cycles, indexed by the head (negative indices wrap): e_k, a_k and Φ_k
        self._e: list[float] = [0.0] * L
        self._a: list[float] = [0.0] * L
        self._rows: list[list[float]] = [[0.0] * p for _ in range(L)]
        self._sum_a = 0.0                                 # Σ of the last N+1 a_j
        self._sum = [0.0] * p                             # Σ of the last N+1 Φ_j
        self._head = 0
        self._count = 0
        self.discrepancy = 0.0

    def observe(self, e: float) -> float:
        """Take the measured error position e_k [rad]; learn once a full window is there.

        Returns the window's mean discrepancy ε/(NT) [rad/s²] (0 until the window is full).
        """
        n = self.n
        h = self._head
        ev = self._e
        ev[h] = e
        self._count += 1
        if self._count < n + 2:
            return 0.0
        T = self.period_s
        y = (e - ev[h - 1] - ev[h - n] + ev[h - n - 1]) / T
        first, last = h - n - 1, h - 1                    # rows k−N−1 and k−1: the window's ends (c = ½)
        ra = self._a
        eps = y - T * (self._sum_a - 0.5 * (ra[first] + ra[last]))   # y − TΣc a = θᵀΨ
        rows = self._rows
        psi = [T * (s - 0.5 * (a + b)) for s, a, b in zip(self._sum, rows[first], rows[last])]
        theta = self.theta
        norm = self.ref2
        for t, p in zip(theta, psi):
            eps -= t * p
            norm += p * p
        self.discrepancy = eps * self._inv_window
        if self.rate > 0.0 and math.isfinite(eps):
            step = self.rate * eps / norm
            # θ ← Π(θ + step Ψ): the projection onto [lower, upper], in place
            theta[:] = [lo if (t := th + step * p) < lo else hi if t > hi else t
                        for th, p, lo, hi in zip(theta, psi, self.lower, self.upper)]
        return self.discrepancy

    def push(self, row: Sequence[float]) -> None:
        """Record this cycle's applied (a_k, Φ_k) [rad/s²] (held over [t_k, t_{k+1})); advances the cycle.

        Call once per :meth:`observe`. row_{k−N−1} (the next slot) leaves the sum, so after the push
        it covers k−N … k, the N+1 rows the next window needs; the slot of cycle k (row_{k−N−2},
        already out of the sum) takes row_k.
        """
        L = self.n + 2
        h = self._head
        a = float(row[0])
        phi = list(map(float, row[1:]))
        out = h + 1 - L                                   # row k−N−1 (a negative index)
        self._sum_a += a - self._a[out]
        self._sum = [s + (x - o) for s, x, o in zip(self._sum, phi, self._rows[out])]
        self._a[h] = a
        self._rows[h] = phi
        self._head = h + 1 if h + 1 < L else 0
