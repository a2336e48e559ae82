"""Divergence guard of a learning player: detect, latch, fall back to a safe policy.

ADP needs an admissible start and a bounded learning law; neither is guaranteed on a
real robot. The guard trips (and latches until :meth:`DivergenceGuard.clear`) when

* a weight, the critic cost or the Hamiltonian residual is not finite;
* the weights leave the trust region: ‖Ŵ − Ŵ₀‖ > ``weight_radius`` ‖Ŵ₀‖, or a rule's
  quadratic consequent loses admissibility (position or velocity gain ≤ 0, checked only
  at :meth:`check_weights` calls);
* |e| or |ė| exceeds its bound, or |e_ic| exceeds ``max_residual``.

While tripped the player applies its fallback policy (PD + compensator with the nominal
LQR gains), stops learning and reports ``status="fallback"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


class DivergenceGuard:
    """Trip conditions and the latched reason.

    Args:
        max_error: bound on |e| [rad]; max_velocity_error: bound on |ė| [rad/s].
        weight_radius: trust-region radius relative to ‖Ŵ₀‖ (dimensionless).
        max_residual: bound on |e_ic| [1/s, normalised].
        reference_weights: Ŵ₀, the centre of the trust region.
    """

    __slots__ = ("max_error", "max_velocity_error", "weight_radius", "max_residual", "w0", "_radius", "reason",
                 "trips")

    def __init__(self, max_error: float, max_velocity_error: float, weight_radius: float, max_residual: float,
                 reference_weights: Sequence[float]) -> None:
        self.max_error = max_error
        self.max_velocity_error = max_velocity_error
        self.weight_radius = weight_radius
        self.max_residual = max_residual
        self.w0 = [float(x) for x in reference_weights]
        norm2 = sum(x * x for x in self.w0) or 1.0
        self._radius = weight_radius * math.sqrt(norm2)
        self.reason = ""
        self.trips = 0

    @property
    def tripped(self) -> bool:
        return bool(self.reason)

    def trip(self, reason: str) -> None:
        """Latch a trip (keeps the first reason)."""
        if not self.reason:
            self.reason = reason
            self.trips += 1

    def clear(self) -> None:
        self.reason = ""

    def check_state(self, e: float, de: float) -> bool:
        """Trip on a non-finite or out-of-bound tracking error; True if (now) tripped."""
        if not (math.isfinite(e) and math.isfinite(de)):
            self.trip("non-finite tracking error")
        elif abs(e) > self.max_error:
            self.trip(f"|e| = {abs(e):.3g} rad > {self.max_error:.3g} rad")
        elif abs(de) > self.max_velocity_error:
            self.trip(f"|de| = {abs(de):.3g} rad/s > {self.max_velocity_error:.3g} rad/s")
        return self.tripped

    def check_learning(self, weights: Sequence[float], cost: float, residual: float) -> bool:
        """Trip on a non-finite cost/residual, a residual out of bound or weights out of the trust region."""
        if not (math.isfinite(cost) and math.isfinite(residual)):
            self.trip("non-finite critic cost or residual")
            return True
        if abs(residual) > self.max_residual:
            self.trip(f"|e_ic| = {abs(residual):.3g} > {self.max_residual:.3g}")
            return True
        d = math.dist(weights, self.w0)  # one C call (correctly rounded up to ~1 ulp: only the boundary may differ)
        if not math.isfinite(d):
            self.trip("non-finite critic weight")
        elif d > self._radius:
            self.trip(f"weights left the trust region (|W - W0| = {d:.3g})")
        return self.tripped

    def check_weights(self, weights: Sequence[float], n_rules: int) -> bool:
        """Admissibility of each rule's consequent (w1, w2, w3): w2 > 0 and w3 > 0 (positive gains).

        The policy of a rule is a ∝ −(w2 s1 + 2 w3 s2): both gains must be positive for the
        local closed loop to be stable (an inadmissible initial critic trips at once).
        """
        for k in range(n_rules):
            w1, w2, w3 = weights[3 * k: 3 * k + 3]
            if not (math.isfinite(w1) and math.isfinite(w2) and math.isfinite(w3)):
                self.trip(f"rule {k}: non-finite weight")
                break
            if w2 <= 0.0 or w3 <= 0.0:
                self.trip(f"rule {k}: inadmissible consequent (w2={w2:.3g}, w3={w3:.3g} must be > 0)")
                break
        return self.tripped
