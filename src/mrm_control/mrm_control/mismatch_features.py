"""Features that can represent a model mismatch: the regressor Φ of the learned policy's bias.

A quadratic value in (e, ė) gives a linear policy, which cannot cancel a friction error that
switches with the direction of motion. The player's policy therefore carries, besides the
critic's feedback a_fb = −(1/2r)∂Ĵ/∂ė, a bias −θᵀΦ that cancels the identified part of the
error acceleration the plant adds to the model (:mod:`mrm_control.identifier`). Φ holds the
model terms of the compensator (eq. 24) that can be wrong, each as the error acceleration
[rad/s²] that a +100 % error of that term would cause, so θ_j is the relative error of term j
(zero on a perfect model; Remark 1 bounds |F̃| — here |θ_j| ≤ ``mismatch_bound``):

Friction-regime rules (the Y_i F̃ regressor of eqs. 2-3, split by the direction of motion):
    IF q̇_d is Positive: Φ_P = −g μ_P(v) (f̂_c,  f̂_s S(v),  f̂_b v)
    IF q̇_d is Negative: Φ_N = −g μ_N(v) (−f̂_c, −f̂_s S(v), f̂_b v)
with v the compensator's friction velocity (q̂̇ lag-compensated), μ_P = ½(1 + tanh(v/ε)),
μ_N = 1 − μ_P (the compensator's own smoothed sign: μ_P − μ_N = sgn_ε(v)) and the Stribeck-zone
membership S(v) = exp(−f̂_τ v²). Separate rules let the Coulomb, Stribeck and viscous errors
differ per direction (and together represent a constant bias: μ_P + μ_N = 1).
Feed-forward terms:
    Φ_a = −g ā_ff   (the applied inertia + coupling feed-forward g⁻¹q̂̈ + Î_c, low-passed):
          rotor-inertia error and the coupling (neighbour) terms of eq. (4);
    Φ_τ = −g τ̄_s/γ (the applied τ_s feed-forward): torque-sensor gain error (and link-side
          model terms that scale with τ_s).
"""

from __future__ import annotations

import math

from mrm_control.compensator import JointEstimate

#: names of the components of Φ (and of θ), in order
MISMATCH_LABELS: tuple[str, ...] = ("P coulomb", "P stribeck", "P viscous", "N coulomb", "N stribeck", "N viscous",
                                    "feed-forward acc", "tau_s feed-forward")
N_MISMATCH = len(MISMATCH_LABELS)


class MismatchFeatures:
    """Φ(v, ā_ff, τ̄_s) of one joint (see the module docstring).

    Args:
        est: the joint's estimate (g, f̂_b, f̂_c, f̂_s, f̂_τ, γ).
        sign_velocity: ε of the smoothed sign [rad/s] (the compensator's).
    """

    __slots__ = ("_g", "_c", "_s", "_b", "_tau", "_inv_eps")

    def __init__(self, est: JointEstimate, sign_velocity: float) -> None:
        g = est.g
        self._g = g
        self._c, self._s, self._b = g * est.friction_coulomb, g * est.friction_static, g * est.friction_viscous
        self._tau = est.friction_stribeck
        self._inv_eps = 1.0 / sign_velocity

    @property
    def reference_acceleration(self) -> float:
        """g (f̂_c + f̂_s) [rad/s²], the modelled breakaway level as an acceleration (> 0 if any friction)."""
        return self._c + self._s

    def __call__(self, v: float, acc_ff: float, tau_ff: float) -> list[float]:
        """Φ [rad/s²] at friction velocity v [rad/s], applied acceleration feed-forward ``acc_ff``
        [N·m, motor side] and applied τ_s feed-forward ``tau_ff`` [N·m, motor side]."""
        x = v * self._inv_eps
        mp = 0.5 * (1.0 + math.tanh(x)) if -20.0 < x < 20.0 else (1.0 if x > 0.0 else 0.0)
        mn = 1.0 - mp
        st = self._s * math.exp(-self._tau * v * v)
        bv = self._b * v
        g = self._g
        return [-mp * self._c, -mp * st, -mp * bv, mn * self._c, mn * st, -mn * bv, -g * acc_ff, -g * tau_ff]
