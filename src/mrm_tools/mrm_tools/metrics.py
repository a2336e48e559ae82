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


def metrics_table_rows(metrics: list[dict]) -> tuple[list[str], list[list[str]]]:
    """Header and rows (strings) of the standard metrics table, one row per run."""
    def j(v: list[float]) -> str:
        return " / ".join(f"{x:.2f}" for x in v)

    head = ["run", "RMS q̂ [mrad]", "peak q̂ [mrad]", "RMS true [mrad]", "u peak [N·m]",
            "τ_s peak [N·m]", "|f| peak [N]", "|f| RMS [N]", "≤0.1 N", "chatter [N·m/s]", "W drift [%]"]
    rows = []
    for mt in metrics:
        rows.append([
            mt["label"], j(mt["track_rms_mrad"]), j(mt["track_peak_mrad"]),
            j(mt["true_rms_mrad"]) if "true_rms_mrad" in mt else "-",
            j(mt["motor_torque_peak_nm"]), j(mt["tau_s_peak_nm"]),
            f"{mt['force_peak_n']:.3f}", f"{mt['force_rms_n']:.3f}", f"{100 * mt['force_comfort_fraction']:.0f} %",
            j(mt["chattering_nm_per_s"]),
            j(mt["weight_drift_percent"]) if mt["weight_drift_percent"] else "-",
        ])
    return head, rows
