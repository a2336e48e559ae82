"""Joint friction of eq. (2), motor side, vectorised over joints.

The paper's eq. (2) (with the Stribeck exponent f_τ that the print garbles as
f̂_ic, see paper-notes) gives the motor-shaft friction torque of joint i as a
function of the *joint* velocity q̇_i:

    f_r(q, q̇) = f_b q̇ + (f_s exp(−f_τ q̇²) + f_c) sgn(q̇) + f_p(q, q̇)

Units: f_b [N·m·s/rad], f_c and f_s [N·m], f_τ [s²/rad²], all motor side; the
generalised (joint-output) friction force is γ·f_r.

Position-dependent term (the paper only bounds it, |f_p| ≤ b_Fp): a ripple of
the Coulomb level with the joint angle, as a gear-mesh eccentricity gives,

    f_p(q, q̇) = a_p sin(2π q / P_p) sgn(q̇),   a_p ≤ f_c,

so the total sliding friction stays dissipative.

Sign function: the exact ``sgn`` is what the *controllers* may use (``smooth=0``);
the plant uses ``tanh(q̇ / w)`` with a regularisation width w [rad/s] chosen by the
plant so that the stiffest friction slope, γ(f_s + f_c + a_p)/w divided by the
joint's smallest effective inertia, times a reference step stays ≤ 1.5 (the RK4 step
for the explicit integrator, T/2 for the linearly implicit one, which treats this
slope implicitly via :meth:`FrictionModel.slope`). See ``docs/robots.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import math

import numpy as np

_SCALAR_MAX_JOINTS = 12  # up to this, per-joint math calls beat numpy's per-call overhead


@dataclass(frozen=True)
class FrictionParams:
    """Eq. (2) parameters of one joint, motor side.

    Attributes:
        viscous: f_b [N·m·s/rad].
        coulomb: f_c [N·m].
        static: f_s [N·m] (extra breakaway torque above Coulomb).
        stribeck: f_τ [s²/rad²].
        ripple_amplitude: a_p [N·m], position-dependent Coulomb ripple.
        ripple_period: P_p [rad] of the ripple in joint angle.
    """

    viscous: float
    coulomb: float
    static: float
    stribeck: float
    ripple_amplitude: float = 0.0
    ripple_period: float = 2.0 * np.pi

    def scaled(self, factor: float) -> FrictionParams:
        """All torque-like coefficients × ``factor`` (f_τ and the period unchanged)."""
        return FrictionParams(
            self.viscous * factor, self.coulomb * factor, self.static * factor,
            self.stribeck, self.ripple_amplitude * factor, self.ripple_period,
        )


def friction_torque(
    q: np.ndarray | float,
    dq: np.ndarray | float,
    params: FrictionParams,
    smooth: float = 0.0,
) -> np.ndarray | float:
    """Eq. (2) for one joint (scalar or array inputs), motor side [N·m].

    Args:
        q: joint angle [rad].
        dq: joint velocity [rad/s].
        params: the joint's friction parameters.
        smooth: sign regularisation width [rad/s]; 0 = exact sign.
    """
    s = np.sign(dq) if smooth <= 0.0 else np.tanh(np.asarray(dq) / smooth)
    ripple = params.ripple_amplitude * np.sin(2.0 * np.pi * np.asarray(q) / params.ripple_period)
    return (
        params.viscous * dq
        + (params.static * np.exp(-params.stribeck * np.square(dq)) + params.coulomb + ripple) * s
    )


class FrictionModel:
    """Eq. (2) for all joints at once, with preallocated work arrays (plant hot path).

    Args:
        params: one :class:`FrictionParams` per joint.
        smooth: per-joint sign regularisation width [rad/s] (0 = exact sign).
    """

    def __init__(self, params: Sequence[FrictionParams], smooth: np.ndarray | float = 0.0) -> None:
        self.params = tuple(params)
        n = len(self.params)
        self.f_b = np.array([p.viscous for p in self.params])
        self.f_c = np.array([p.coulomb for p in self.params])
        self.f_s = np.array([p.static for p in self.params])
        self.f_tau = np.array([p.stribeck for p in self.params])
        self.a_p = np.array([p.ripple_amplitude for p in self.params])
        self.k_p = np.array([2.0 * np.pi / p.ripple_period for p in self.params])
        self.width = np.broadcast_to(np.asarray(smooth, dtype=float), (n,)).copy()
        self.exact = bool(np.all(self.width <= 0.0))
        if not self.exact and np.any(self.width <= 0.0):
            raise ValueError("friction sign width must be > 0 for every joint or 0 for all")
        self._inv_width = np.zeros(n) if self.exact else 1.0 / self.width
        self._rows = list(zip(self.f_b.tolist(), self.f_c.tolist(), self.f_s.tolist(), self.f_tau.tolist(),
                              self.a_p.tolist(), self.k_p.tolist(), self._inv_width.tolist()))
        self._scalar = n <= _SCALAR_MAX_JOINTS
        self._s = np.empty(n)
        self._a = np.empty(n)
        self.out = np.empty(n)

    @property
    def n(self) -> int:
        return len(self.params)

    def breakaway(self) -> np.ndarray:
        """Largest sliding-friction level per joint, f_s + f_c + a_p [N·m] (motor side)."""
        return self.f_s + self.f_c + self.a_p

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Motor-side friction torque per joint [N·m]; may return an internal buffer (copy to keep)."""
        if self._scalar:
            return self._scalar_call(q, dq)
        s, a, out = self._s, self._a, self.out
        if self.exact:
            np.sign(dq, out=s)
        else:
            np.multiply(dq, self._inv_width, out=s)
            np.tanh(s, out=s)
        np.multiply(q, self.k_p, out=a)
        np.sin(a, out=a)
        np.multiply(a, self.a_p, out=a)
        np.add(a, self.f_c, out=a)
        np.multiply(dq, dq, out=out)
        np.multiply(out, self.f_tau, out=out)
        np.negative(out, out=out)
        np.exp(out, out=out)
        np.multiply(out, self.f_s, out=out)
        np.add(out, a, out=out)
        np.multiply(out, s, out=out)
        np.multiply(dq, self.f_b, out=a)
        np.add(out, a, out=out)
        return out

    def slope(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """∂f_r/∂q̇ per joint [N·m·s/rad] (the regularised sign; 0 width: the slope away from 0).

        The diagonal friction Jacobian the linearly implicit integrator uses.
        """
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        e = np.exp(-self.f_tau * dq * dq)
        level = self.f_s * e + self.f_c + self.a_p * np.sin(self.k_p * q)
        if self.exact:
            s, ds = np.sign(dq), np.zeros_like(dq)
        else:
            s = np.tanh(dq * self._inv_width)
            ds = (1.0 - s * s) * self._inv_width
        return self.f_b - 2.0 * self.f_tau * dq * self.f_s * e * s + level * ds

    def _scalar_call(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The same formula joint by joint with ``math`` (faster for a few joints)."""
        tanh, exp, sin = math.tanh, math.exp, math.sin
        if self.exact:
            return np.array([
                b * v + (s * exp(-t * v * v) + c + a * sin(k * x)) * ((v > 0.0) - (v < 0.0))
                for (b, c, s, t, a, k, _), x, v in zip(self._rows, q.tolist(), dq.tolist())
            ])
        return np.array([
            b * v + (s * exp(-t * v * v) + c + a * sin(k * x)) * tanh(v * w)
            for (b, c, s, t, a, k, w), x, v in zip(self._rows, q.tolist(), dq.tolist())
        ])
