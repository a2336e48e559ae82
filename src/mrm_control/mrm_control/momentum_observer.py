"""External-force observer on the link side of the JTF joints: the generalized-momentum observer.

The balance it uses (``mrm_description.model``; eq. (1) of the paper split at the torque sensor).
Rotor i is a cyclic coordinate of the links-plus-rotors Lagrangian (massless, axisymmetric),
so its Lagrange equation is dσ_i/dt = u_i − f_ri − τ_s,i/γ_i with σ_i its spin momentum:
motor torque and motor friction act only on the rotor side of the sensor. Subtracting
Γσ from the total momentum M q̇ leaves the link-side momentum

    p_L = M q̇ − Γσ = [M_aug(Sq) S q̇]_links            (link rows of the augmented momentum)
    ṗ_L = τ_s + Cᵀ(q, q̇) q̇ − g(q) + Jᵀ(q) f             (C = Sᵀ C_aug S, Ṁ = C + Cᵀ)

with no friction and no q̈ in it. The residual (De Luca et al.)

    r = K (p_L(t) − p_L(0) − ∫₀ᵗ (τ_s + Cᵀq̇ − g + r) dt)   ⇒   ṙ = K (Jᵀf − r)

is a first-order low-pass of the external joint torque with corner K [1/s], and
f̂ = (J Jᵀ + λ² I)⁻¹ J r (damped least squares; a planar arm gets 0 along its axis).

Discrete form on one time base. The encoder positions give the exact mean velocity over
each period, v_{j±½} = ±(q_{j±1} − q_j)/T, so the momentum is formed at the half periods,
p_{j±½} = p_L(½(q_j + q_{j±1}), v_{j±½}), and their difference over one period is balanced by
the τ_s sample of t_j (midpoint rule) — the reading that arrives ``delay_cycles`` periods later:

    r_j = a r_{j−1} + (1 − a) [(p_{j+½} − p_{j−½})/T − (τ_s,j + Cᵀq̇_j − g_j)],   a = e^{−KT}

so a constant external torque gives r = (1 − a^k) Jᵀf (tested against the analytic first-order
response). The measured q̇ (the module's low-passed encoder difference, 1-2 periods late) is not
used: mixing its lag with τ_s's put the robot's own acceleration into r (measured: the closed
force loop then diverged). f̂ refers to t_j = t_k − max(d, 1)·T. Torque-sensor offsets
(:class:`~mrm_control.torque_calibration.TorqueOffsetCalibration`) are subtracted from τ_s;
the dead band on |f̂| is applied by :class:`~mrm_control.wrench_source.EstimatedWrench`.

Where K comes from (:func:`observer_gain`): the force loop closed through the intention
estimator crosses over near ω_c = ω_n√(α_A C_H) (≈ 130 rad/s nominal at α_A = 0.02: the PD's
ω_n² term on the offset o = α_A∫f), with ≈ 55° phase margin before any delay; the observer's
lag costs atan(ω_c/K) there (KT = 0.5 at 1 kHz: 15°, plus 7° per period of τ_s delay), while
its noise grows with K (encoder quantum × link inertia × K, and σ_τ √((1−a)/(1+a))). KT = 0.5
is the measured optimum of that trade (KT = 0.4 / 0.5 / 0.7 / 1.0 on nominal, 3 s:
see docs/algorithm.md E9) and scales with the rate, since both the delay and the noise
are counted in periods.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pinocchio as pin

from mrm_common.errors import ParameterError

#: Default K·T: the observer pole a = e^{−KT}; 0.5 leaves the discrete loop well damped.
DEFAULT_GAIN_TIMES_PERIOD = 0.5


def observer_gain(period_s: float, gain_times_period: float = DEFAULT_GAIN_TIMES_PERIOD) -> float:
    """K [1/s] from the control period: K = (K·T)/T (see the module docstring)."""
    return gain_times_period / period_s


class MomentumObserver:
    """f̂ from q, q̇, τ_s by the link-side generalized-momentum observer.

    Args:
        model: ``RobotModel`` of the chain (augmented links+rotors model, S, link rows, handle Jacobian).
        period_s: control period T [s].
        gain_per_s: K [1/s] (default :func:`observer_gain`); 0 < K·T ≤ 5.
        delay_cycles: age of the τ_s reading [periods]; q, q̇ are delayed to match.
        damping_m: λ of the damped pseudo-inverse [m].
        torque_offset: τ_s offsets [N·m] subtracted from every reading, (n,) or None.

    Attributes:
        residual: r [N·m], (n,) — the estimated external joint torque (before the dead band).
        last: f̂ = J⁻ᵀ r [N], (3,).
        rejected_inputs: non-finite or mis-sized inputs (the last estimate was returned).
    """

    def __init__(self, model, period_s: float = 1e-3, gain_per_s: float | None = None, delay_cycles: int = 1,
                 damping_m: float = 1e-3, torque_offset=None, order: int = 1) -> None:
        if not (period_s > 0.0 and math.isfinite(period_s)):
            raise ParameterError("period_s", f"must be > 0, got {period_s!r}")
        k = observer_gain(period_s) if gain_per_s is None else float(gain_per_s)
        if not (math.isfinite(k) and 0.0 < k * period_s <= 5.0):
            raise ParameterError("gain_per_s", f"K·T must be in (0, 5], got K = {k!r} at T = {period_s}")
        if not (isinstance(delay_cycles, int) and 0 <= delay_cycles <= 100):
            raise ParameterError("delay_cycles", f"must be an integer in 0..100, got {delay_cycles!r}")
        if not (math.isfinite(damping_m) and damping_m >= 0.0):
            raise ParameterError("damping_m", f"must be >= 0, got {damping_m!r}")
        self.model = model
        self.n = int(model.n)
        self.period_s = float(period_s)
        self.gain_per_s = k
        self.a = math.exp(-k * period_s)
        self.delay_cycles = delay_cycles
        self.lam2 = damping_m * damping_m
        if order not in (1, 2):
            raise ParameterError("order", f"must be 1 or 2, got {order!r}")
        self.order = order
        self.set_offset(torque_offset)
        self._am, self._ad = model.aug_model, model.aug_model.createData()
        self._lm, self._ld = model.link_model, model.link_model.createData()
        self._S, self._ST = model.S, model.ST
        self._link_v = model.link_v
        self._frame = model.tool_frame_link
        self.rejected_inputs = 0
        self.reset()

    def set_offset(self, torque_offset) -> None:
        """Use these τ_s offsets [N·m] from now on (None = zero)."""
        off = np.zeros(self.n) if torque_offset is None else np.asarray(torque_offset, dtype=float)
        if off.shape != (self.n,) or not np.isfinite(off).all():
            raise ParameterError("torque_offset", f"needs {self.n} finite values, got {torque_offset!r}")
        self.torque_offset = off

    def reset(self) -> None:
        """Forget the residual, the delay line and the previous sample (the next input restarts)."""
        self._q: deque = deque(maxlen=max(self.delay_cycles, 1) + 2)
        self._tau: deque = deque(maxlen=2)
        self._eff: deque = deque(maxlen=max(self.delay_cycles, 1) + 1)   # applied efforts e_{k−1}, e_{k−2}, …
        self._p_half: tuple | None = None
        self._r1 = self._r2 = np.zeros(self.n)
        self.residual = np.zeros(self.n)
        self.last = np.zeros(3)

    # ------------------------------------------------------------------ model terms
    def link_momentum(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """p_L = [M_aug(Sq) S q̇]_links: link-side momentum [N·m·s], (n,)."""
        m_aug = pin.crba(self._am, self._ad, self._S @ q)
        m_aug = np.triu(m_aug) + np.triu(m_aug, 1).T
        return (m_aug @ (self._S @ dq))[self._link_v]

    def momentum_rate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Cᵀq̇ − g: the link-side momentum rate without τ_s and Jᵀf [N·m], (n,)."""
        va = self._S @ dq
        c_aug = pin.computeCoriolisMatrix(self._am, self._ad, self._S @ q, va)
        return self._ST @ (c_aug.T @ va) - pin.computeGeneralizedGravity(self._lm, self._ld, q)

    def momentum_terms(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p_L, Cᵀq̇ − g) at one state."""
        return self.link_momentum(q, dq), self.momentum_rate(q, dq)

    def jump_matrix(self, q: np.ndarray) -> np.ndarray:
        """B(q) = [M_aug S]_links M⁻¹: the jump of τ_s per unit jump of the applied effort γu, (n, n).

        A command change Δe at t_j changes q̈ at once by M⁻¹Δe (M = SᵀM_aug S, joint-output side);
        q, q̇ and the friction (a function of q̇) are continuous, so τ_s = ṗ_L − Cᵀq̇ + g − Jᵀf jumps
        by the change of ṗ_L = [M_aug S]_links q̈ + …, i.e. by B Δe (the rest, Γ-weighted, goes into
        the rotors: B = I − γ[M_aug S]_rotors M⁻¹).
        """
        m_aug = pin.crba(self._am, self._ad, self._S @ q)
        m_aug = np.triu(m_aug) + np.triu(m_aug, 1).T
        ms = m_aug @ self._S
        return np.linalg.solve((self._ST @ ms).T, ms[self._link_v].T).T

    def solve(self, q: np.ndarray, residual: np.ndarray) -> np.ndarray:
        """f̂ = (J Jᵀ + λ² I)⁻¹ J r [N], (3,)."""
        j = pin.computeFrameJacobian(self._lm, self._ld, q, self._frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        return np.linalg.solve(j @ j.T + self.lam2 * np.eye(3), j @ residual)

    # ------------------------------------------------------------------ step
    def update(self, q, dq, tau_s, applied_effort=None) -> np.ndarray:
        """One period: returns f̂ [N] in base_link, (3,); holds the last on bad input.

        ``dq`` is checked but not used: the momentum comes from the encoder positions (midpoint
        differences), which keeps p and the τ_s samples on one time base (see the module docstring).
        ``applied_effort``: the joint-output torque γu [N·m] the bridge applied over [t_{k−1}, t_k)
        (None = unknown: no jump correction). With it, the midpoint balance uses the mean of τ_s over
        [t_{j−½}, t_{j+½}], τ_s(t_j⁻) + ½ B(q_j)(e_j − e_{j−1}) (:meth:`jump_matrix`): the sample is
        taken just before the command change at t_j, the second half-period runs under the new command.
        """
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        tau_s = np.asarray(tau_s, dtype=float)
        n = self.n
        if q.shape != (n,) or dq.shape != (n,) or tau_s.shape != (n,) or not (
                np.isfinite(q).all() and np.isfinite(dq).all() and np.isfinite(tau_s).all()):
            self.rejected_inputs += 1
            return self.last.copy()
        if applied_effort is not None:
            e = np.asarray(applied_effort, dtype=float)
            if e.shape != (n,) or not np.isfinite(e).all():
                self.rejected_inputs += 1
                return self.last.copy()
            self._eff.append(e)
        else:
            self._eff.clear()
        self._q.append(q)
        self._tau.append(tau_s - self.torque_offset)
        lag = max(self.delay_cycles, 1)          # sample j = k − lag: its τ_s is in, and q_{j+1}
        if len(self._q) < lag + 2 or len(self._tau) < lag - self.delay_cycles + 1:
            return self.last.copy()
        T = self.period_s
        qm1, qj, qp1 = self._q[-lag - 2], self._q[-lag - 1], self._q[-lag]
        tau_j = self._tau[-(lag - self.delay_cycles) - 1]
        v_minus, v_plus = (qj - qm1) / T, (qp1 - qj) / T
        cached = self._p_half
        if cached is not None and cached[0] is qm1 and cached[1] is qj:
            p_minus = cached[2]                     # this period's p_{j−½} is the last one's p_{j+½}
        else:
            p_minus = self.link_momentum(0.5 * (qm1 + qj), v_minus)
        p_plus = self.link_momentum(0.5 * (qj + qp1), v_plus)
        self._p_half = (qj, qp1, p_plus)
        rate = self.momentum_rate(qj, 0.5 * (v_minus + v_plus))
        if len(self._eff) >= lag + 1:           # e_j = eff[−lag] (over [t_j, t_j+1)), e_{j−1} = eff[−lag−1]
            tau_j = tau_j + 0.5 * (self.jump_matrix(qj) @ (self._eff[-lag] - self._eff[-lag - 1]))
        w = (p_plus - p_minus) / T - (tau_j + rate)
        r = self.a * self.residual + (1.0 - self.a) * w
        if self.order == 2:                  # a second identical pole: critically damped, lag 2/K
            self._r1, r = r, self.a * self._r2 + (1.0 - self.a) * r
            self._r2 = r
            self.residual = self._r1
            f = self.solve(qj, r)
            if not (np.isfinite(r).all() and np.isfinite(f).all()):
                self.rejected_inputs += 1
                return self.last.copy()
            self.last = f
            return f.copy()
        f = self.solve(qj, r)
        if not (np.isfinite(r).all() and np.isfinite(f).all()):
            self.rejected_inputs += 1
            return self.last.copy()
        self.residual, self.last = r, f
        return f.copy()
