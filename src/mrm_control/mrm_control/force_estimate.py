"""Human force on the handle estimated from the joint torque sensors: f̂ = J⁻ᵀ(model − τ_s).

The link side of every joint obeys (``mrm_description.model``: τ_s is the torque the gearbox
output transmits to link i, and the human force acts on tool0)

    τ_link(q, q̇, q̈) = τ_s + Jᵀ(q) f

where τ_link is the rigid-body torque the links need (links plus the rotors that ride
on them: the link rows of the augmented inverse dynamics, ``model_terms="links+rotors"``,
exact for the emulated plant) or the links alone (``"links"``: M_link q̈ + C q̇ + G,
which ignores the carried rotors' reactions, ≈ I_m γ q̈ per carried rotor). Hence

    f̂ = argmin |Jᵀ f − r|² + λ² |f|²  =  (J Jᵀ + λ² I)⁻¹ J r,    r = τ_link − τ_s

(damped least squares; a planar arm gets f̂ = 0 along its axis). The sign is the
opposite of the brief's "τ_s − model" because τ_s here is the torque *on* the link.
q̈ is the derivative of q̇ through a critically damped state-variable filter
(:class:`~mrm_control.filters.CriticalSvf`). By default (``consistent=True``) q, q̇ and τ_s
pass through the same filter, so every term of r carries the same delay 2/ω and f̂ is a
smoothed, 2/ω-late copy of f (measured: far smaller error than mixing raw q̇, τ_s with a
delayed q̈, whose mismatch is M·Δq̈). ``delay_cycles`` aligns q, q̇ with a τ_s reading that
is that many periods old; on the plant's one-period-old τ_s it made no measurable
difference (q̈ from differenced q̇ is itself half a period late), so the default is 0.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pinocchio as pin

from mrm_common.errors import ParameterError
from mrm_control.filters import CriticalSvf

MODEL_TERMS = ("links+rotors", "links")


class ForceEstimator:
    """f̂ from q, q̇ and τ_s on a ``mrm_description.model.RobotModel``.

    Args:
        model: the robot model (handle Jacobian, link and augmented Pinocchio models).
        period_s: control period T [s].
        acceleration_bandwidth_hz: corner of the q̈ filter [Hz] (delay 2/ω = 2.1 ms at 150 Hz: in the
            closed intention loop delay costs more than noise; 50 Hz is smoother open loop).
        damping_m: λ of the damped pseudo-inverse [m].
        delay_cycles: age of the τ_s reading in periods (q, q̇, q̈ are delayed to match).
        model_terms: ``"links+rotors"`` (exact for the plant) or ``"links"``.
        consistent: filter q, q̇, τ_s like q̈ (same delay) instead of using them raw.

    Attributes:
        rejected_inputs: non-finite or mis-sized inputs (the last estimate was returned).
    """

    def __init__(
        self,
        model,
        period_s: float = 1e-3,
        acceleration_bandwidth_hz: float = 150.0,
        damping_m: float = 1e-3,
        delay_cycles: int = 0,
        model_terms: str = "links+rotors",
        consistent: bool = True,
    ) -> None:
        if model_terms not in MODEL_TERMS:
            raise ParameterError("model_terms", f"must be one of {', '.join(MODEL_TERMS)}; got {model_terms!r}")
        if not (damping_m >= 0.0 and math.isfinite(damping_m)):
            raise ParameterError("damping_m", f"must be >= 0, got {damping_m!r}")
        if delay_cycles < 0 or delay_cycles > 100:
            raise ParameterError("delay_cycles", f"must be in 0..100, got {delay_cycles!r}")
        self.model = model
        self.n = int(model.n)
        self.model_terms = model_terms
        self.lam2 = damping_m * damping_m
        self.delay_cycles = int(delay_cycles)
        self.consistent = bool(consistent)
        self._svf = CriticalSvf(3 * self.n if consistent else self.n, acceleration_bandwidth_hz, period_s)
        self._history: deque[tuple[np.ndarray, np.ndarray, np.ndarray]] = deque(maxlen=self.delay_cycles + 1)
        self._exact = model_terms == "links+rotors" and all(
            hasattr(model, a) for a in ("aug_model", "S", "link_v"))
        if self._exact:
            self._aug_data = model.aug_model.createData()
        self._link_data = model.link_model.createData()
        self.last = np.zeros(3)
        self.rejected_inputs = 0

    def reset(self) -> None:
        """Forget the filter and the delay line."""
        self._svf.reset()
        self._history.clear()
        self.last = np.zeros(3)

    def link_torque(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """τ_link(q, q̇, q̈): link-side torque the rigid bodies need [N·m], (n,)."""
        m = self.model
        if self._exact:
            s = m.S
            return pin.rnea(m.aug_model, self._aug_data, s @ q, s @ dq, s @ ddq)[m.link_v]
        return pin.rnea(m.link_model, self._link_data, q, dq, ddq).copy()

    def solve(self, q: np.ndarray, residual: np.ndarray) -> np.ndarray:
        """f̂ = (J Jᵀ + λ² I)⁻¹ J r for a residual r = τ_link − τ_s [N], (3,)."""
        j = np.asarray(self.model.handle_jacobian(q), dtype=float)[:3]
        return np.linalg.solve(j @ j.T + self.lam2 * np.eye(3), j @ residual)

    def update(self, q: np.ndarray, dq: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        """One step: returns f̂ [N] in base_link, shape (3,); holds the last value on bad input."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        tau_s = np.asarray(tau_s, dtype=float)
        n = self.n
        if q.shape != (n,) or dq.shape != (n,) or tau_s.shape != (n,) or not (
                np.isfinite(q).all() and np.isfinite(dq).all() and np.isfinite(tau_s).all()):
            self.rejected_inputs += 1
            return self.last.copy()
        if self.consistent:
            rates = self._svf.update(q.tolist() + dq.tolist() + tau_s.tolist())
            xs = self._svf.x
            ddq = np.array(rates[n:2 * n])
            q, dq, tau_s = np.array(xs[:n]), np.array(xs[n:2 * n]), np.array(xs[2 * n:])
        else:
            ddq = np.array(self._svf.update(dq.tolist()))
        self._history.append((q, dq, ddq))
        qd, dqd, ddqd = self._history[0]
        f = self.solve(qd, self.link_torque(qd, dqd, ddqd) - tau_s)
        if not np.isfinite(f).all():
            self.rejected_inputs += 1
            return self.last.copy()
        self.last = f
        return f.copy()

