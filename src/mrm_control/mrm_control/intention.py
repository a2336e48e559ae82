"""Human motion-intention estimator, eqs. (8)-(11) of the paper in a stable residual form.

Per learning axis a of ``base_link`` (default: the axes the handle can move along):

    ẑ_Hd,a = z_a + W_aᵀ S(f_a, z_a − z_ref,a, ż_a)                        (9, residual form)
    W_a ← Π[(1 − T λ) W_a + T α_A f_a S⁻ / (ε + S⁻ᵀS⁻)]                    (10)-(11), discrete

S are normalised Gaussian RBFs (:mod:`mrm_control.rbf`), S⁻ the features of the
previous step (the ones that produced the command the force now answers), λ a
leakage [1/s] and Π the projection onto |W| ≤ ``max_offset_m`` (so |ẑ − z| is
bounded). The sign is +f S: gradient descent on E = ½|f|² when f = G_H(z_Hd − z) − C_H ż
and the robot follows ẑ (the paper's −α_A f S diverges). The normalised step makes the
offset rate α_A·f independent of where the features are.

Then q̂ = ξ⁻¹(ẑ_Hd) (:mod:`mrm_control.ik`), and with δ = q̂ − q, Δδ = (δ_k − δ_{k−1})/T and a
critically damped state-variable filter D at ``filter_bandwidth_hz`` (:mod:`mrm_control.filters`):

    q̂̇ = q̇ + L[Δδ],   q̂̈ = D[q̇]' + D[L[Δδ]]'    (``residual_derivative: difference``, default)

with L a first-order low-pass at ``residual_rate_filter_hz`` (100 Hz: it removes the
Nyquist-rate gain 2/T of the difference that otherwise sustains a period-2 limit cycle at rest).

so only the small residual δ is differentiated (the measured motion is not delayed) and the
tracking error a player sees is e = −δ, ė ≈ −δ̇. NaN/inf inputs hold the last good
estimate and are counted; nothing non-finite is ever published. Defaults and the
measurements behind them: ``docs/algorithm.md``, "Intention estimator" (E1-E8).

Optional lead (``lead_zero_rad_s`` = ω_i > 0; docs/algorithm.md E10): o = ẑ_Hd − z gets
β·LP_{ω_d}(f_a), β = α_A(1/ω_i − 1/ω_d), LP a first-order low-pass at the players' PD zero
ω_d = ω_n/(2ζ). The players turn o into z̈ = (ω_n² + 2ζω_n s)·o, so the force loop's zero moves from
ω_d to ω_i: (α_A/s + β ω_d/(s + ω_d))·(ω_n² + 2ζω_n s) = α_A ω_n² (1 + s/ω_i)/s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from operator import add, mul, sub
from typing import Any

import numpy as np

from mrm_common.errors import ParameterError
from mrm_common.schema import Field, validate
from mrm_common.signals import IntentionSample, JointStateSample, WrenchSample
from mrm_control.base import IntentionEstimatorBase
from mrm_control.filters import CriticalSvf
from mrm_control.ik import HandleKinematics
from mrm_control.force_loop_bound import ForceLoopBound, force_loop_bound
from mrm_control.rbf import AxisRbf

PARAMS: dict[str, Field] = {
    "learning_rate": Field("float", default=0.07, low=0.0, high=100.0,
                           doc="α_A: offset rate per newton of force [m/(N·s)]"),
    "leakage_per_s": Field("float", default=1.0, low=0.0, high=1000.0, doc="λ: weight leakage [1/s]"),
    "max_offset_m": Field("float", default=0.005, low=1e-6, high=1.0, doc="projection bound on each weight = max |ẑ − z| per axis [m]"),
    "normalised_gradient": Field("bool", default=True, doc="divide the step by (ε + SᵀS)"),
    "rbf_centres": Field("floats", default=[-1.0, 0.0, 1.0], low=-100.0, high=100.0,
                         doc="RBF centres per input, normalised units"),
    "rbf_width": Field("float", default=1.0, low=1e-3, high=100.0, doc="RBF width, normalised units"),
    "force_scale_n": Field("float", default=10.0, low=1e-6, high=1e4, doc="f normalisation [N]"),
    "position_scale_m": Field("float", default=0.03, low=1e-6, high=10.0, doc="z − z_ref normalisation [m]"),
    "velocity_scale_mps": Field("float", default=1.0, low=1e-6, high=100.0, doc="ż normalisation [m/s]"),
    "force_clip_n": Field("float", default=20.0, low=1e-3, high=1e4, doc="|f_a| used for learning is clipped here [N]"),
    "axes": Field("str", default="auto", choices=("auto", "x", "y", "z", "xy", "xz", "yz", "xyz"),
                  doc="base_link axes that learn; auto = those the handle can move along"),
    "filter_bandwidth_hz": Field("float", default=30.0, low=0.1, high=5000.0,
                                 doc="corner of the derivative filters (group delay 2/ω) [Hz]"),
    "residual_derivative": Field("str", default="difference", choices=("difference", "filter"),
                                 doc="δ̇ by backward difference (no lag) or from the filter (lag 2/ω)"),
    "residual_rate_filter_hz": Field("float", default=100.0, low=0.0, high=5000.0,
                                     doc="first-order low-pass on Δδ (0 = off) [Hz]"),
    "lead_zero_rad_s": Field("float", default=0.0, low=0.0, high=1e4,
                             doc="ω_i: > 0 adds the lead β·LP_ω_d(f) to the offset, β = α_A(1/ω_i − 1/ω_d), which "
                                 "moves the force loop's zero from the players' PD zero ω_d to ω_i [rad/s] (0 = off)"),
    "pd_zero_rad_s": Field("float", default=0.0, low=0.0, high=1e5,
                           doc="ω_d = ω_n/(2ζ) of the players' PD [rad/s] (make_estimator sets it; the lead needs it)"),
    "pd_bandwidth_rad_s": Field("float", default=0.0, low=0.0, high=1e5,
                                doc="ω_n of the players' PD [rad/s] (make_estimator sets it; the force-loop bound needs it)"),
    "force_loop_delay_periods": Field("float", default=0.0, low=0.0, high=100.0,
                                      doc="the force loop's delay outside the estimator [periods]: 0.5 in lockstep (the "
                                          "hold), 1.5 in real time (+ the command's period); make_estimator sets it; "
                                          "0 = no bound on the force-loop gain (docs/algorithm.md E11)"),
    "force_loop_phase_rad": Field("float", default=1.2, low=0.01, high=3.0,
                                  doc="κ: the force-loop gain is lowered so that ω_c·τ ≤ κ for the identified human "
                                      "damping [rad] (rings from ≈ 1.6-1.9, E11)"),
    "damping_id_highpass_hz": Field("float", default=10.0, low=0.1, high=1000.0,
                                    doc="corner of the high-passes of the human-damping identification [Hz] (above "
                                        "the handshake's band)"),
    "damping_id_window_s": Field("float", default=0.2, low=0.005, high=100.0,
                                 doc="averaging window of the human-damping identification [s]"),
    "ik": Field("str", default="auto", choices=("auto", "analytic", "dls"),
                doc="ξ⁻¹: closed form (2-joint planar only), damped least squares, or auto"),
    "ik_damping_m": Field("float", default=1e-3, low=0.0, high=1.0, doc="DLS damping λ [m]"),
    "ik_iterations": Field("int", default=4, low=1, high=100, doc="DLS steps per cycle"),
    "ik_tolerance_m": Field("float", default=1e-7, low=0.0, high=1e-2, doc="DLS stop tolerance [m]"),
}

_EPS = 1e-9
_AXIS = {"x": 0, "y": 1, "z": 2}


_F64 = np.dtype(np.float64)


def _floats(values: Any) -> list[float]:
    """A float64 numpy vector (fast path) or any sequence of numbers, as a list of floats."""
    if type(values) is np.ndarray and values.ndim == 1 and (values.dtype is _F64 or values.dtype == _F64):
        return values.tolist()
    return [float(v) for v in values]


def validate_params(params: Mapping[str, Any] | None, prefix: str = "") -> dict[str, Any]:
    """Fill defaults and check ranges; raises ParameterError naming the (prefixed) key."""
    return validate(params or {}, PARAMS, prefix=prefix, err=ParameterError)


class IntentionEstimator(IntentionEstimatorBase):
    """Residual-form RBF intention estimator with q̂ = ξ⁻¹(ẑ_Hd).

    Args:
        kinematics: ξ, its Jacobian and inverse (``Planar2Link`` or ``DampedLeastSquaresIK``).
        params: see :data:`PARAMS` (validated here).
        period_s: control period T [s].
        initial_position: q published before the first good input (default zeros).
        joint_limits: (lower, upper) [rad] per joint; q̂ is clamped into them (counted as
            ``joint_limited``), so the intention never asks for a position the joint cannot reach.
        param_prefix: prefix for error messages (e.g. ``estimator.params.``).

    Attributes:
        counts: ``rejected_inputs`` (non-finite/malformed, estimate held), ``missing_force``,
            ``clipped_force``, ``stamp_mismatch``, ``offset_saturated`` (projection active),
            ``joint_limited`` (q̂ clamped into the joint limits).
    """

    def __init__(
        self,
        kinematics: HandleKinematics,
        params: Mapping[str, Any] | None = None,
        period_s: float = 1e-3,
        initial_position: Sequence[float] | np.ndarray | None = None,
        joint_limits: tuple[Sequence[float], Sequence[float]] | None = None,
        param_prefix: str = "",
    ) -> None:
        p = validate_params(params, param_prefix)
        if not (period_s > 0.0 and math.isfinite(period_s)):
            raise ParameterError(param_prefix + "period_s", f"must be > 0, got {period_s!r}")
        self.params = p
        self.kin = kinematics
        self.n = kinematics.n_joints
        self.period_s = float(period_s)
        self.rbf = AxisRbf(p["rbf_centres"], p["rbf_width"],
                           (p["force_scale_n"], p["position_scale_m"], p["velocity_scale_mps"]))
        self._alpha_t = p["learning_rate"] * self.period_s
        self._decay = max(0.0, 1.0 - p["leakage_per_s"] * self.period_s)
        self._wmax = p["max_offset_m"]
        wi, wd = p["lead_zero_rad_s"], p["pd_zero_rad_s"]
        if wi > 0.0 and not wi < wd:
            raise ParameterError(param_prefix + "lead_zero_rad_s",
                                 f"must be below pd_zero_rad_s = ω_n/(2ζ) ({wd!r}) for a lead, got {wi!r}")
        self._lead_gain = p["learning_rate"] * (1.0 / wi - 1.0 / wd) if wi > 0.0 else 0.0
        self._lead_a = 1.0 - math.exp(-wd * self.period_s) if wi > 0.0 else 0.0
        self._fclip = p["force_clip_n"]
        self._normalised = p["normalised_gradient"]
        self._fixed_axes = None if p["axes"] == "auto" else tuple(_AXIS[c] for c in p["axes"])
        self._difference = p["residual_derivative"] == "difference"
        fc = p["residual_rate_filter_hz"]
        self._rate_a = 1.0 - math.exp(-2.0 * math.pi * fc * self.period_s) if fc > 0.0 else 1.0
        self._svf_delta = CriticalSvf(self.n, p["filter_bandwidth_hz"], self.period_s)
        self._svf_rate = CriticalSvf(self.n, p["filter_bandwidth_hz"], self.period_s)
        if initial_position is not None and len(initial_position) != self.n:
            raise ParameterError(param_prefix + "initial_position", f"needs {self.n} values, got {len(initial_position)}")
        if joint_limits is not None:
            lo, hi = ([float(v) for v in joint_limits[0]], [float(v) for v in joint_limits[1]])
            if len(lo) != self.n or len(hi) != self.n or any(not a < b for a, b in zip(lo, hi)):
                raise ParameterError(param_prefix + "joint_limits", f"need {self.n} pairs lower < upper")
            self._limits: tuple[list[float], list[float]] | None = (lo, hi)
        else:
            self._limits = None
        q0 = [float(v) for v in initial_position] if initial_position is not None else [0.0] * self.n
        z0 = self.kin.position(q0)
        zeros = np.zeros(self.n)
        self._last = IntentionSample(0, np.array(q0), zeros, zeros.copy(), np.array(z0, dtype=float))
        self.counts = {"rejected_inputs": 0, "missing_force": 0, "clipped_force": 0,
                       "stamp_mismatch": 0, "offset_saturated": 0, "joint_limited": 0}
        self.reset()

    # ------------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget weights and filter state; the next good input starts everything again from there."""
        self._started = False
        self.axes: tuple[int, ...] = ()
        self.force_loop: ForceLoopBound | None = None
        """E11: the force-loop gain bound (built at the first sample, when the axes are known; None = off)."""
        self.weights: dict[int, list[float]] = {}
        self._features: dict[int, tuple[list[float], float]] = {}
        self._z_ref = [0.0, 0.0, 0.0]
        self._q_hat = list(self._last.position.tolist())
        self.offset = [0.0, 0.0, 0.0]
        self._lead_f = [0.0, 0.0, 0.0]
        self._svf_delta.reset()
        self._svf_rate.reset()
        self._delta_prev: list[float] | None = None
        self._rate_prev: list[float] | None = None

    def _start(self, q: list[float], z: list[float]) -> None:
        if self._fixed_axes is not None:
            axes = self._fixed_axes
        else:
            jac = self.kin.jacobian(q)
            axes = tuple(a for a in range(3) if math.sqrt(sum(v * v for v in jac[a])) > 1e-6)
        self.axes = axes
        self.force_loop = force_loop_bound(self.params, self.period_s, axes)
        self.weights = {a: [0.0] * self.rbf.size for a in axes}
        self._features = {}
        self._z_ref = list(z)
        self._q_hat = list(q)
        self._started = True

    def inverse_kinematics(self, z: Sequence[float], q_guess: Sequence[float]) -> np.ndarray:
        """ξ⁻¹(z) near ``q_guess`` (used to map the true z_Hd to joint space for evaluation)."""
        return np.array(self.kin.inverse([float(v) for v in z], [float(v) for v in q_guess]))

    def _hold(self, stamp_ns: int) -> IntentionSample:
        self.counts["rejected_inputs"] += 1
        last = self._last
        return IntentionSample(stamp_ns, last.position, last.velocity, last.acceleration, last.cartesian)

    # ------------------------------------------------------------------------------------------
    def update(self, joint_state: JointStateSample, wrench: WrenchSample | None) -> IntentionSample:
        """One step at t_k (see the module docstring); returns q̂, q̂̇, q̂̈, ẑ_Hd stamped t_k."""
        stamp = joint_state.stamp_ns
        try:
            q = _floats(joint_state.position)
            dq = _floats(joint_state.velocity)
            f = [0.0, 0.0, 0.0] if wrench is None else _floats(wrench.force)
        except (TypeError, ValueError):
            return self._hold(stamp)
        if len(q) != self.n or len(dq) != self.n or len(f) != 3:
            return self._hold(stamp)
        if not math.isfinite(sum(q) + sum(dq) + sum(f)) or not math.isfinite(sum(map(abs, f))):
            return self._hold(stamp)
        if wrench is None:
            self.counts["missing_force"] += 1
        elif wrench.stamp_ns != stamp:
            self.counts["stamp_mismatch"] += 1

        kin = self.kin
        z = kin.position(q)
        zd = kin.velocity(q, dq)
        if not self._started:
            self._start(q, z)
        bound = self.force_loop
        scale = bound.update(f, zd) if bound is not None else 1.0   # E11: the gain for the human present
        zhat = list(z)
        wmax, fclip = self._wmax, self._fclip
        for a in self.axes:
            fa = f[a]
            if fa > fclip or fa < -fclip:
                self.counts["clipped_force"] += 1
                fa = fclip if fa > 0.0 else -fclip
            w = self.weights[a]
            prev = self._features.get(a)
            if prev is not None:
                s_prev, nrm = prev
                g = scale * self._alpha_t * fa / (_EPS + nrm) if self._normalised else scale * self._alpha_t * fa
                d = self._decay
                w = [d * wj + g * sj for wj, sj in zip(w, s_prev)]
                if max(w) > wmax or min(w) < -wmax:
                    self.counts["offset_saturated"] += 1
                    w = [wmax if v > wmax else (-wmax if v < -wmax else v) for v in w]
                self.weights[a] = w
            s, nrm = self.rbf.features(fa, z[a] - self._z_ref[a], zd[a])
            self._features[a] = (s, nrm)
            o = sum(map(mul, w, s))
            if self._lead_gain:
                lp = self._lead_f[a] = self._lead_f[a] + self._lead_a * (fa - self._lead_f[a])
                o += scale * self._lead_gain * lp
            self.offset[a] = o
            zhat[a] = z[a] + o

        q_hat = kin.inverse(zhat, q)  # branch / warm start: the current q
        if not math.isfinite(sum(q_hat)):
            return self._hold(stamp)
        if self._limits is not None:
            lo, hi = self._limits
            clamped = [lo[i] if v < lo[i] else (hi[i] if v > hi[i] else v) for i, v in enumerate(q_hat)]
            if clamped != q_hat:
                self.counts["joint_limited"] += 1
                q_hat = clamped
        self._q_hat = q_hat
        delta = list(map(sub, q_hat, q))
        ddq = self._svf_rate.update(dq)
        if self._difference:
            d_prev = self._delta_prev if self._delta_prev is not None else delta
            inv_t = 1.0 / self.period_s
            raw = [(d - p) * inv_t for d, p in zip(delta, d_prev)]
            rate_a = self._rate_a
            if rate_a < 1.0 and self._rate_prev is not None:
                ddelta = [r + rate_a * (v - r) for r, v in zip(self._rate_prev, raw)]
            else:
                ddelta = raw
            self._rate_prev = ddelta
            self._delta_prev = delta
            self._svf_delta.update(ddelta)
            acc_delta = self._svf_delta.v
        else:
            ddelta = self._svf_delta.update(delta)
            acc_delta = self._svf_delta.a
        vel = list(map(add, dq, ddelta))
        acc = list(map(add, ddq, acc_delta))
        out = IntentionSample(stamp, np.array(q_hat), np.array(vel), np.array(acc), np.array(zhat))
        self._last = out
        return out
