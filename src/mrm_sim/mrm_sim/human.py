"""Emulated human: the limb model of eq. (7) and the handshake intention z_Hd(t).

Limb (eq. 7), force the hand exerts on the handle [N], base_link:

    f = −C_H ż + G_H (z_Hd − z),   C_H, G_H diagonal 3×3 [N·s/m], [N/m].

Handshake intention (the ground truth z_Hd for evaluation):

    z_Hd(t) = c + A · r(t) a(t) · sin φ(t)

with centre c [m], amplitude A per axis [m], a smooth ramp-in r(t) (quintic
smoothstep over ``ramp_s``), and seeded per-cycle variation: cycle k lasts
1/f_k with f_k = f₀(1 + δ_k), δ_k ~ U[−v_f, v_f], and has amplitude factor
a_k = 1 + ε_k, ε_k ~ U[−v_a, v_a]. Between knots t_k and t_{k+1} the frequency
and amplitude factor blend from (f_k, a_k) to (f_{k+1}, a_{k+1}) with the
quintic smoothstep σ(s) = 10s³ − 15s⁴ + 6s⁵ (σ', σ'' vanish at both ends), and
φ = 2π∫f dt in closed form, so z_Hd is C² (position, velocity and acceleration
continuous across cycle boundaries) and f(t), a(t) never leave the bounds.
"""

from __future__ import annotations

import bisect
import math

import numpy as np


def smoothstep5(s: float) -> tuple[float, float, float]:
    """σ(s), σ'(s), σ''(s) of the quintic smoothstep, s clipped to [0, 1]."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    s2 = s * s
    return s2 * s * (10.0 - 15.0 * s + 6.0 * s2), 30.0 * s2 * (1.0 - s) ** 2, 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)


class HandshakeIntention:
    """Intended hand trajectory z_Hd(t) of a handshake (see module docstring).

    Args:
        centre: c [m] in base_link, (3,).
        amplitude: A [m] per base_link axis, (3,).
        frequency_hz: f₀ [Hz] (0 = the hand holds still at c).
        frequency_variation: v_f, ± fraction per cycle.
        amplitude_variation: v_a, ± fraction per cycle.
        ramp_s: amplitude ramp-in time [s] (0 = none).
        rng: a numpy Generator or a seed; the per-cycle draws come from it in order,
            so the trajectory does not depend on the order of queries.
    """

    def __init__(self, centre, amplitude, frequency_hz: float = 1.0, frequency_variation: float = 0.1,
                 amplitude_variation: float = 0.2, ramp_s: float = 1.0,
                 rng: np.random.Generator | int | None = 0) -> None:
        self.centre = np.asarray(centre, dtype=float).reshape(3)
        self.amplitude = np.asarray(amplitude, dtype=float).reshape(3)
        if not (np.all(np.isfinite(self.centre)) and np.all(np.isfinite(self.amplitude))):
            raise ValueError("handshake centre and amplitude must be finite")
        if not (0.0 <= frequency_variation < 1.0 and 0.0 <= amplitude_variation < 1.0):
            raise ValueError("handshake variations must be fractions in [0, 1)")
        if frequency_hz < 0.0 or ramp_s < 0.0:
            raise ValueError("handshake frequency and ramp time must be >= 0")
        self.f0, self.vf, self.va, self.ramp_s = float(frequency_hz), float(frequency_variation), float(amplitude_variation), float(ramp_s)
        self._rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self._t: list[float] = [0.0]
        self._phi: list[float] = [0.0]
        self._f: list[float] = []
        self._a: list[float] = []
        if self.f0 > 0.0:
            self._draw()
            self._draw()

    def _draw(self) -> None:
        u, w = self._rng.uniform(-1.0, 1.0, size=2)
        self._f.append(self.f0 * (1.0 + self.vf * u))
        self._a.append(1.0 + self.va * w)

    def _extend(self, t: float) -> None:
        while self._t[-1] <= t:
            k = len(self._t) - 1
            T = 1.0 / self._f[k]
            self._phi.append(self._phi[k] + 2.0 * math.pi * T * 0.5 * (self._f[k] + self._f[k + 1]))
            self._t.append(self._t[k] + T)
            self._draw()

    def knots(self, t_end: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cycle start times [s], frequencies f_k [Hz] and amplitude factors a_k up to ``t_end``."""
        if self.f0 == 0.0:
            return np.zeros(1), np.zeros(1), np.ones(1)
        self._extend(t_end)
        k = len(self._t)
        return np.array(self._t), np.array(self._f[:k]), np.array(self._a[:k])

    def scalars(self, t: float) -> tuple[float, float, float, float, float, float]:
        """(R, R', R'', φ, ω, ω') at t: envelope r·a and its derivatives, phase and angular rate."""
        if self.f0 == 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        t = max(float(t), 0.0)
        self._extend(t)
        k = bisect.bisect_right(self._t, t) - 1
        T = self._t[k + 1] - self._t[k]
        s = (t - self._t[k]) / T
        sg, dsg, ddsg = smoothstep5(s)
        f_k, df = self._f[k], self._f[k + 1] - self._f[k]
        a_k, da = self._a[k], self._a[k + 1] - self._a[k]
        s4 = s * s * s * s
        phi = self._phi[k] + 2.0 * math.pi * T * (f_k * s + df * s4 * (2.5 - 3.0 * s + s * s))
        w = 2.0 * math.pi * (f_k + df * sg)
        dw = 2.0 * math.pi * df * dsg / T
        a, d_a, dd_a = a_k + da * sg, da * dsg / T, da * ddsg / (T * T)
        if self.ramp_s > 0.0:
            r, dr, ddr = smoothstep5(t / self.ramp_s)
            dr /= self.ramp_s
            ddr /= self.ramp_s * self.ramp_s
        else:
            r, dr, ddr = 1.0, 0.0, 0.0
        return r * a, dr * a + r * d_a, ddr * a + 2.0 * dr * d_a + r * dd_a, phi, w, dw

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(z_Hd [m], ż_Hd [m/s], z̈_Hd [m/s²]) at time t [s] (t < 0 is treated as 0)."""
        R, dR, ddR, phi, w, dw = self.scalars(t)
        sp, cp = math.sin(phi), math.cos(phi)
        A = self.amplitude
        return (
            self.centre + A * (R * sp),
            A * (dR * sp + R * w * cp),
            A * (ddR * sp + (2.0 * dR * w + R * dw) * cp - R * w * w * sp),
        )

    def positions(self, ts: np.ndarray) -> np.ndarray:
        """z_Hd at many times [s] at once (vectorised; same values as :meth:`position`), (len(ts), 3)."""
        ts = np.maximum(np.asarray(ts, dtype=float).ravel(), 0.0)
        if self.f0 == 0.0 or ts.size == 0:
            return np.tile(self.centre, (ts.size, 1))
        self._extend(float(ts.max()))
        tk = np.asarray(self._t)
        k = np.searchsorted(tk, ts, side="right") - 1
        f = np.asarray(self._f)
        a = np.asarray(self._a)
        phi_k = np.asarray(self._phi)
        T = tk[k + 1] - tk[k]
        s = np.clip((ts - tk[k]) / T, 0.0, 1.0)
        sg = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
        df = f[k + 1] - f[k]
        phi = phi_k[k] + 2.0 * np.pi * T * (f[k] * s + df * s**4 * (2.5 - 3.0 * s + s * s))
        R = a[k] + (a[k + 1] - a[k]) * sg
        if self.ramp_s > 0.0:
            r = np.clip(ts / self.ramp_s, 0.0, 1.0)
            R = R * r * r * r * (10.0 - 15.0 * r + 6.0 * r * r)
        return self.centre + np.outer(R * np.sin(phi), self.amplitude)

    def position(self, t: float) -> np.ndarray:
        """z_Hd(t) [m] only (cheaper)."""
        R, _, _, phi, _, _ = self.scalars(t)
        return self.centre + self.amplitude * (R * math.sin(phi))


class HumanLimb:
    """Eq. (7): the force the human's hand exerts on the handle.

    Args:
        damping: C_H diagonal [N·s/m], (3,).
        stiffness: G_H diagonal [N/m], (3,).
        intention: the intended trajectory z_Hd(t).
    """

    def __init__(self, damping, stiffness, intention: HandshakeIntention) -> None:
        self.damping = np.asarray(damping, dtype=float).reshape(3)
        self.stiffness = np.asarray(stiffness, dtype=float).reshape(3)
        if np.any(self.damping < 0.0) or np.any(self.stiffness < 0.0):
            raise ValueError("C_H and G_H must be >= 0")
        self.intention = intention

    def force_at(self, z_hd: np.ndarray, z: np.ndarray, dz: np.ndarray) -> np.ndarray:
        """f = −C_H ż + G_H (z_Hd − z) [N] for a given intention sample."""
        return self.stiffness * (z_hd - z) - self.damping * dz

    def force(self, t: float, z: np.ndarray, dz: np.ndarray) -> np.ndarray:
        """f at time t [s] for handle position z [m] and velocity ż [m/s]."""
        return self.force_at(self.intention.position(t), z, dz)
