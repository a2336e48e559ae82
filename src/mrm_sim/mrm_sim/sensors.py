"""Emulated sensors of the joint modules and the handle force sensor.

Per joint, once per control period T:

* encoder: q_m = δ_q · round(q / δ_q) (δ_q = resolution [rad]; 0 = exact);
* velocity: backward difference of the *quantised* positions, then a first-order
  low-pass y ← y + α (x − y), α = 1 − exp(−2π f_c T) (f_c = cutoff [Hz]);
* joint torque sensor: k_τ τ_s + b_τ + N(0, σ_τ²) (gain k_τ, offset b_τ: 1, 0 unless a scenario's
  ``plant.mismatch`` says otherwise), read ``delay`` periods late (ring buffer; the reading at
  t_k is the sample taken at t_{k−delay});
* handle force sensor: f + N(0, σ_f²) per axis.

Optional DBC quantisation rounds and clips every signal to the CAN resolutions
of :mod:`mrm_common.can_scaling`, so a run here matches one through the CAN path.
All noise comes from one seeded ``numpy.random.Generator``, drawn in blocks of
``NOISE_BLOCK`` periods (the same values, in the same order, as one draw per period).
The per-period work is done with Python floats (faster than numpy on a few joints).
"""

from __future__ import annotations

import numpy as np

from mrm_common import can_scaling

NOISE_BLOCK = 100  # periods of noise drawn at once
# (1000 periods cost ≈ 0.1 ms for q/τ_s and ≈ 0.15 ms for the force in one cycle — with the z_Hd table's
# refill, the slipped tick before every second of a 1 kHz real-time run; 100: ≈ 11 + 15 µs every 0.1 s)


def quantise_array(x: np.ndarray, scale: tuple[float, float, float]) -> np.ndarray:
    """Round to the resolution and clip to the range of a CAN signal (vectorised)."""
    res, lo, hi = scale
    return np.clip(np.round(np.asarray(x) / res) * res, lo, hi)


class JointSensors:
    """Encoders, velocity filters and joint torque sensors of n modules.

    Args:
        encoder_resolution: δ_q per joint [rad] (0 = no quantisation).
        velocity_cutoff_hz: f_c per joint [Hz].
        torque_noise_std: σ_τ per joint [N·m].
        torque_delay_cycles: τ_s reading age per joint [periods].
        period_s: control period T [s].
        rng: noise source.
        noise: False = no noise and no delay (quantisation and filter stay).
        dbc_quantisation: also quantise q, q̇, τ_s to the CAN DBC resolutions.
        torque_gain: k_τ per joint (reading = k_τ τ_s + b_τ); torque_offset: b_τ per joint [N·m].
    """

    def __init__(self, encoder_resolution, velocity_cutoff_hz, torque_noise_std, torque_delay_cycles,
                 period_s: float, rng: np.random.Generator, noise: bool = True, dbc_quantisation: bool = False,
                 torque_gain=1.0, torque_offset=0.0) -> None:
        self.resolution = np.asarray(encoder_resolution, dtype=float)
        self.n = n = self.resolution.size
        self.cutoff_hz = np.broadcast_to(np.asarray(velocity_cutoff_hz, dtype=float), (n,)).copy()
        self.alpha = 1.0 - np.exp(-2.0 * np.pi * self.cutoff_hz * period_s)
        self.period_s = float(period_s)
        self.noise = bool(noise)
        self.torque_std = np.broadcast_to(np.asarray(torque_noise_std, dtype=float), (n,)).copy() if noise else np.zeros(n)
        delay = np.broadcast_to(np.asarray(torque_delay_cycles, dtype=int), (n,)).copy()
        self.delay = delay if noise else np.zeros(n, dtype=int)
        self.dbc = bool(dbc_quantisation)
        self.rng = rng
        self._hist = np.zeros((int(self.delay.max()) + 1, n))
        self._head = 0
        self._cols = np.arange(n)
        self._q_prev: list[float] = [0.0] * n  # the last encoder reading [rad] (lists: the hot path)
        self._v: list[float] = [0.0] * n  # the filtered velocity [rad/s]
        self._quantise = self.resolution > 0.0
        self._all_quantised = bool(np.all(self._quantise))
        self._res_safe = np.where(self._quantise, self.resolution, 1.0)
        self._inv_res = 1.0 / self._res_safe
        self._inv_T = 1.0 / self.period_s
        self._L = self._hist.shape[0]
        self._res_l, self._inv_res_l = self._res_safe.tolist(), self._inv_res.tolist()
        self._quant_l, self._alpha_l = self._quantise.tolist(), self.alpha.tolist()
        self._std_l, self._delay_l = self.torque_std.tolist(), self.delay.tolist()
        self._uniform_delay = self._delay_l[0] if len(set(self._delay_l)) == 1 else None
        self._gain_l = np.broadcast_to(np.asarray(torque_gain, dtype=float), (n,)).tolist()
        self._offset_l = np.broadcast_to(np.asarray(torque_offset, dtype=float), (n,)).tolist()
        self._calibrated = all(g == 1.0 for g in self._gain_l) and not any(self._offset_l)
        self._noise: list = []
        self._noise_i = 0

    def quantise_position(self, q: np.ndarray) -> np.ndarray:
        """Encoder reading [rad]."""
        if self._all_quantised:
            return np.round(q * self._inv_res) * self._res_safe
        return np.where(self._quantise, np.round(q * self._inv_res) * self._res_safe, q)

    def reset(self, q: np.ndarray, tau_s: np.ndarray) -> None:
        """Start at rest at q [rad]; the τ_s history holds ``tau_s`` [N·m] (noise-free)."""
        self._q_prev = self._quantise_list(np.asarray(q, dtype=float).tolist())
        self._v = [0.0] * self.n
        row = np.broadcast_to(np.asarray(tau_s, dtype=float), (self.n,)).tolist()
        if not self._calibrated:
            row = [g * t + b for g, t, b in zip(self._gain_l, row, self._offset_l)]
        self._hist_l = [list(row) for _ in range(self._L)]
        self._head = 0

    def _quantise_list(self, q: list) -> list:
        return [float(round(x * i)) * r if k else x
                for x, i, r, k in zip(q, self._inv_res_l, self._res_l, self._quant_l)]

    def sample(self, q: np.ndarray, tau_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One period's readings from the true q [rad] and τ_s [N·m]: (q_m, q̇_m, τ_m), fresh arrays."""
        q_l, v_l, tau_l = self.sample_lists(q, tau_s)
        qm, vm, tau_m = np.array(q_l), np.array(v_l), np.array(tau_l)
        if self.dbc:
            return (quantise_array(qm, can_scaling.POSITION), quantise_array(vm, can_scaling.VELOCITY),
                    quantise_array(tau_m, can_scaling.JOINT_TORQUE))
        return qm, vm, tau_m

    def sample_lists(self, q: np.ndarray, tau_s: np.ndarray) -> tuple[list, list, list]:
        """As :meth:`sample` before DBC quantisation, as float lists (never changed afterwards)."""
        qm = self._quantise_list(q.tolist())
        inv_T = self._inv_T
        self._v = v = [y + a * ((x - p) * inv_T - y) for y, a, x, p in zip(self._v, self._alpha_l, qm, self._q_prev)]
        self._q_prev = qm
        L = self._L
        self._head = head = (self._head + 1) % L
        if self.noise:
            if self._noise_i >= len(self._noise):
                self._noise, self._noise_i = self.rng.standard_normal((NOISE_BLOCK, self.n)).tolist(), 0
            e = self._noise[self._noise_i]
            self._noise_i += 1
            row = [t + sd * x for t, sd, x in zip(tau_s.tolist(), self._std_l, e)]
        else:
            row = tau_s.tolist()
        if not self._calibrated:
            row = [g * t + b for g, t, b in zip(self._gain_l, row, self._offset_l)]
        hist = self._hist_l
        hist[head] = row                          # rows are replaced, never changed in place
        if self._uniform_delay is not None:
            return qm, v, hist[(head - self._uniform_delay) % L]
        return qm, v, [hist[(head - d) % L][i] for i, d in enumerate(self._delay_l)]


class ForceSensor:
    """Handle force sensor: f + N(0, σ²) per axis [N] (optionally DBC-quantised).

    Args:
        noise_std: σ [N].
        rng: noise source.
        noise: False = exact.
        dbc_quantisation: round and clip to the CAN FORCE signal.
    """

    def __init__(self, noise_std: float, rng: np.random.Generator, noise: bool = True, dbc_quantisation: bool = False) -> None:
        self.noise_std = float(noise_std) if noise else 0.0
        self.rng = rng
        self.dbc = bool(dbc_quantisation)
        self._noise: list = []
        self._noise_i = 0

    def sample(self, f: np.ndarray) -> np.ndarray:
        """The reading [N], a fresh (3,) array."""
        if self.noise_std > 0.0:
            if self._noise_i >= len(self._noise):
                self._noise, self._noise_i = self.rng.standard_normal((NOISE_BLOCK, 3)).tolist(), 0
            e = self._noise[self._noise_i]
            self._noise_i += 1
            sd = self.noise_std
            out = np.array([x + sd * y for x, y in zip(np.asarray(f, dtype=float).tolist(), e)])
        else:
            out = np.array(f, dtype=float)
        return quantise_array(out, can_scaling.FORCE) if self.dbc else out
