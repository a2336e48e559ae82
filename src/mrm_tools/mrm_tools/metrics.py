"""Run metrics of issue 3 (tracking, torques, interaction force, chattering, weight drift).

All metrics are computed after the settle time. Tracking is reported in mrad,
torques in N·m, forces in N, chattering in N·m/s (total variation of the
joint-side torque command per second), weight drift in % over the last quarter.

Each metric uses the samples where its inputs are finite (a run that ended in a safe state,
or a bag with missing messages, still gets its figures over its valid part); ``valid_fraction``
says how much of the window that was per input (1.0 everywhere for a complete run, where the
figures are exactly those over all samples).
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


def _valid(x: np.ndarray) -> np.ndarray:
    """Rows of ``x`` (samples) whose values are all finite."""
    if x.size == 0:
        return np.zeros(len(x), dtype=bool)
    return np.all(np.isfinite(x.reshape(len(x), -1)), axis=1)


def _per_joint(x: np.ndarray, fn, n: int) -> list[float]:
    """``fn`` over the finite rows of ``x`` per column; nan where none is finite."""
    ok = _valid(x)
    if len(x) and ok.all():
        return fn(x).tolist()  # the very same arithmetic as over all samples
    return fn(x[ok]).tolist() if ok.any() else [math.nan] * n


def compute_metrics(s: RunSeries) -> dict:
    """All metrics of one run as a flat JSON-ready dict (per-joint values as lists)."""
    m = s.window()
    t = s.t[m]
    e = (s.q - s.q_hat)[m]
    peak = lambda x: np.max(np.abs(x), axis=0)  # noqa: E731
    out: dict = {
        "label": s.label,
        "samples": int(m.sum()),
        "finite": bool(np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.effort))),
        "track_rms_mrad": _per_joint(1e3 * e, _rms, s.n),
        "track_peak_mrad": _per_joint(1e3 * e, peak, s.n),
    }
    valid = {"tracking": e, "motor_torque": s.motor_torque[m], "tau_s": s.tau_s[m], "force": s.force[m],
             "effort": s.effort[m]}
    if s.q_true is not None:
        et = (s.q - s.q_true)[m]
        out["true_rms_mrad"] = _per_joint(1e3 * et, _rms, s.n)
        out["true_peak_mrad"] = _per_joint(1e3 * et, peak, s.n)
    out["motor_torque_peak_nm"] = _per_joint(s.motor_torque[m], peak, s.n)
    out["tau_s_peak_nm"] = _per_joint(s.tau_s[m], peak, s.n)
    f = s.force[m]
    ok = _valid(f)
    fn = np.linalg.norm(f if len(f) and ok.all() else f[ok], axis=1)
    out["force_peak_n"] = float(np.max(fn)) if fn.size else math.nan
    out["force_rms_n"] = float(_rms(fn)) if fn.size else math.nan
    out["force_comfort_fraction"] = float(np.mean(fn <= FORCE_COMFORT_N)) if fn.size else math.nan
    out["chattering_nm_per_s"] = _chattering(t, s.effort[m], s.n)
    out["valid_fraction"] = {k: float(np.mean(_valid(v))) if len(v) else math.nan for k, v in valid.items()}
    out["weight_drift_percent"] = [weight_drift_percent(w[m]) for w in s.weights]
    if s.fallback is not None:
        out["fallback_cycles"] = int(np.sum(s.fallback[m] > 0))
    return out


def _chattering(t: np.ndarray, effort: np.ndarray, n: int) -> list[float]:
    """Total variation of the command per second over consecutive finite samples [N·m/s]."""
    if len(t) < 2:
        return [math.nan] * n
    ok = _valid(effort)
    pair = ok[1:] & ok[:-1]
    if pair.all():
        dur = float(t[-1] - t[0])
        tv = np.sum(np.abs(np.diff(effort, axis=0)), axis=0)
    else:
        dur = float(np.sum(np.diff(t)[pair]))
        tv = np.sum(np.abs(np.diff(effort, axis=0)[pair]), axis=0)
    return (tv / dur).tolist() if dur > 0 else [math.nan] * n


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
