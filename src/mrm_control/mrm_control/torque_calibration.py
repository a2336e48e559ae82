"""Torque-sensor offsets calibrated at start-up (robot at rest, no human), from the link-side balance.

With no external force the link side obeys ṗ_L = τ_s + Cᵀq̇ − g (see
:mod:`mrm_control.momentum_observer`); a constant sensor offset b makes the reading
τ_m = τ_s + b. Over a window [t₀, t₁] of N samples the balance integrates exactly, whatever
small motion there is (no q̈, no friction, no gravity assumption):

    b̂ = mean(τ_m + Cᵀq̇ − g) − (p_L(t₁) − p_L(t₀)) / (t₁ − t₀)

so the arm may settle or creep while it is calibrated. Checks (a failed check raises
:class:`~mrm_common.errors.CalibrationError` naming what failed, and the caller keeps the
offsets it had):

* at rest: max |q̇| ≤ ``max_speed_rad_s`` (a moving arm is not "at rest"; a human pushing
  moves it);
* no human / constant offset: the two half-window estimates agree within
  ``consistency_sigmas`` standard errors of the sensor noise σ_τ (√(2·2/N)·σ_τ) plus
  ``consistency_floor_nm``: a force that changes during the window, or an offset that drifts,
  shows up as a difference of the halves;
* plausible: |b̂| ≤ ``max_offset_nm`` per joint.

Duration: N = ``samples`` periods. The offset's standard error is σ_τ/√N (0.01 N·m, N = 200:
0.7 mN·m, i.e. ≈ 2 mN at a 0.3 m lever, well under the observer's noise), and 200 periods
are 0.2 s at 1 kHz — short against a start-up, long against the observer's 1/K.
"""

from __future__ import annotations

import math

import numpy as np

from mrm_common.errors import CalibrationError, ParameterError


class TorqueOffsetCalibration:
    """Accumulates N samples of (q, q̇, τ_m) and returns the τ_s offsets [N·m].

    Args:
        observer: a :class:`~mrm_control.momentum_observer.MomentumObserver` (its model terms are used).
        period_s: sample period T [s].
        samples: N (≥ 20, even).
        noise_std_nm: σ_τ per joint [N·m] (the sensors' specified noise).
        max_speed_rad_s, consistency_sigmas, consistency_floor_nm, max_offset_nm: the checks.
    """

    def __init__(self, observer, period_s: float, samples: int = 200, noise_std_nm=0.01,
                 max_speed_rad_s: float = 0.05, consistency_sigmas: float = 5.0,
                 consistency_floor_nm: float = 0.01, max_offset_nm: float = 5.0) -> None:
        if not (isinstance(samples, int) and samples >= 20 and samples % 2 == 0):
            raise ParameterError("calibration_samples", f"must be an even integer >= 20, got {samples!r}")
        self.observer = observer
        self.n = observer.n
        self.period_s = float(period_s)
        self.samples = samples
        self.noise_std = np.broadcast_to(np.asarray(noise_std_nm, dtype=float), (self.n,)).copy()
        self.max_speed = float(max_speed_rad_s)
        self.sigmas = float(consistency_sigmas)
        self.floor = float(consistency_floor_nm)
        self.max_offset = float(max_offset_nm)
        self._rows: list[tuple[np.ndarray, np.ndarray, float]] = []   # (p_L, β without offset, max|q̇|)

    @property
    def done(self) -> bool:
        """N samples are in."""
        return len(self._rows) >= self.samples

    def add(self, q, dq, tau_m) -> None:
        """One sample (non-finite samples are skipped)."""
        q, dq, tau_m = (np.asarray(x, dtype=float) for x in (q, dq, tau_m))
        if not (np.isfinite(q).all() and np.isfinite(dq).all() and np.isfinite(tau_m).all()):
            return
        p, rate = self.observer.momentum_terms(q, dq)
        self._rows.append((p, tau_m + rate, float(np.max(np.abs(dq)))))

    def _estimate(self, rows) -> np.ndarray:
        p = np.array([r[0] for r in rows])
        beta = np.array([r[1] for r in rows])
        span = (len(rows) - 1) * self.period_s
        # trapezoidal mean of β over the span, minus the momentum change over it
        mean_beta = (beta[1:] + beta[:-1]).sum(axis=0) * 0.5 / (len(rows) - 1)
        return mean_beta - (p[-1] - p[0]) / span

    def result(self) -> np.ndarray:
        """The offsets b̂ [N·m], (n,), after the checks.

        Raises:
            CalibrationError: too few samples, the arm moved, the halves disagree, or |b̂| implausible.
        """
        rows = self._rows[:self.samples]
        if len(rows) < self.samples:
            raise CalibrationError(f"torque-offset calibration needs {self.samples} finite samples, got {len(rows)}")
        speed = max(r[2] for r in rows)
        if speed > self.max_speed:
            raise CalibrationError(f"torque-offset calibration: the arm moved (max |q̇| = {speed:.3g} rad/s "
                                   f"> {self.max_speed} rad/s); it must be at rest with no human")
        b = self._estimate(rows)
        half = self.samples // 2
        d = np.abs(self._estimate(rows[:half + 1]) - self._estimate(rows[half:]))
        tol = self.sigmas * self.noise_std * math.sqrt(4.0 / self.samples) + self.floor
        bad = np.nonzero(d > tol)[0]
        if bad.size:
            i = int(bad[0])
            raise CalibrationError(f"torque-offset calibration: joint_{i + 1} halves differ by {d[i]:.3g} N·m "
                                   f"(> {tol[i]:.3g}): a force or a drifting offset during the window")
        big = np.nonzero(np.abs(b) > self.max_offset)[0]
        if big.size:
            i = int(big[0])
            raise CalibrationError(f"torque-offset calibration: joint_{i + 1} offset {b[i]:.3g} N·m "
                                   f"exceeds ±{self.max_offset} N·m")
        return b
