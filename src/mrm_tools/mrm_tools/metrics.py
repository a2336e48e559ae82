"""Run metrics of issue 3 (tracking, torques, interaction force, chattering, weight drift).

All metrics are computed after the settle time. Tracking is reported in mrad,
torques in N·m, forces in N, chattering in N·m/s (total variation of the
joint-side torque command per second), weight drift in % over the last quarter.
"""

from __future__ import annotations

import math

import numpy as np

from mrm_tools.series import RunSeries

FORCE_COMFORT_N = 0.1
"""The paper's comfort level: interaction force ≤ 0.1 N."""


def _rms(x: np.ndarray, axis: int = 0) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=axis))


def weight_drift_percent(w: np.ndarray) -> float:
    """‖W(end) − W(start of last quarter)‖ / ‖W(start of last quarter)‖ in %."""
    if w.size == 0 or len(w) < 4:
        return float("nan")
    w0 = w[3 * len(w) // 4]
    w1 = w[-1]
    denom = float(np.linalg.norm(w0))
    return 100.0 * float(np.linalg.norm(w1 - w0)) / denom if denom > 0 else float("nan")


def compute_metrics(s: RunSeries) -> dict:
    """All metrics of one run as a flat JSON-ready dict (per-joint values as lists)."""
    m = s.window()
    t = s.t[m]
    dur = float(t[-1] - t[0]) if len(t) > 1 else float("nan")
    e = (s.q - s.q_hat)[m]
    out: dict = {
        "label": s.label,
        "samples": int(m.sum()),
        "finite": bool(np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.effort))),
        "track_rms_mrad": (1e3 * _rms(e)).tolist(),
        "track_peak_mrad": (1e3 * np.max(np.abs(e), axis=0)).tolist(),
    }
    if s.q_true is not None:
        et = (s.q - s.q_true)[m]
        out["true_rms_mrad"] = (1e3 * _rms(et)).tolist()
        out["true_peak_mrad"] = (1e3 * np.max(np.abs(et), axis=0)).tolist()
    out["motor_torque_peak_nm"] = np.max(np.abs(s.motor_torque[m]), axis=0).tolist()
    out["tau_s_peak_nm"] = np.max(np.abs(s.tau_s[m]), axis=0).tolist()
    fn = np.linalg.norm(s.force[m], axis=1)
    out["force_peak_n"] = float(np.max(fn))
    out["force_rms_n"] = float(_rms(fn))
    out["force_comfort_fraction"] = float(np.mean(fn <= FORCE_COMFORT_N))
    tv = np.sum(np.abs(np.diff(s.effort[m], axis=0)), axis=0)
    out["chattering_nm_per_s"] = (tv / dur).tolist() if dur > 0 else [math.nan] * s.n
    out["weight_drift_percent"] = [weight_drift_percent(w[m]) for w in s.weights]
    if s.fallback is not None:
        out["fallback_cycles"] = int(np.sum(s.fallback[m] > 0))
    return out


def windowed_rms_mrad(s: RunSeries, window_s: float = 2.0) -> list[float]:
    """Tracking RMS vs q̂ (all joints pooled) per consecutive window after settle [mrad]."""
    m = s.window()
    t, e = s.t[m], (s.q - s.q_hat)[m]
    edges = np.arange(t[0], t[-1] + 1e-9, window_s)
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (t >= a) & (t < b)
        if sel.any():
            out.append(float(1e3 * np.sqrt(np.mean(np.square(e[sel])))))
    return out


METRIC_ROWS = (
    ("track_rms_mrad", "tracking RMS vs q̂", "mrad"),
    ("track_peak_mrad", "tracking peak vs q̂", "mrad"),
    ("true_rms_mrad", "tracking RMS vs true intention", "mrad"),
    ("true_peak_mrad", "tracking peak vs true intention", "mrad"),
    ("motor_torque_peak_nm", "motor torque u peak", "N·m"),
    ("tau_s_peak_nm", "joint torque τ_s peak", "N·m"),
    ("force_peak_n", "interaction force peak", "N"),
    ("force_rms_n", "interaction force RMS", "N"),
    ("force_comfort_fraction", "time with |f| ≤ 0.1 N", "%"),
    ("chattering_nm_per_s", "chattering (TV of γu per s)", "N·m/s"),
    ("weight_drift_percent", "critic-weight drift, last quarter", "%"),
    ("fallback_cycles", "cycles in fallback", "-"),
)


def _fmt(v) -> str:
    if isinstance(v, list):
        return " / ".join(_fmt(x) for x in v) if v else "-"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.3g}"
    return str(v)


def metrics_table_rows(metrics: list[dict]) -> tuple[list[str], list[list[str]]]:
    """Header and rows (strings) of the metrics table: one row per metric, one column per run.

    Per-joint values are shown as ``joint 1 / joint 2 / …``.
    """
    head = ["metric", "unit"] + [mt["label"] for mt in metrics]
    rows = []
    for key, name, unit in METRIC_ROWS:
        if not any(key in mt for mt in metrics):
            continue
        vals = []
        for mt in metrics:
            v = mt.get(key, "-")
            if key == "force_comfort_fraction" and isinstance(v, float):
                v = 100.0 * v
            vals.append(_fmt(v))
        rows.append([name, unit] + vals)
    return head, rows
