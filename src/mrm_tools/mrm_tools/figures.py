"""PNG figures of one or more runs, laid out like the paper's Figs. 3-7.

Every function takes a list of :class:`~mrm_tools.series.RunSeries` so runs
(e.g. ``fuzzy_nzsg`` vs ``actor_critic``) appear side by side in one figure.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mrm_tools.series import RunSeries


def _joint_axes(n: int, title: str):
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.4 * n + 0.6), sharex=True, squeeze=False)
    fig.suptitle(title)
    return fig, axes[:, 0]


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _run_columns(n: int, runs: list[RunSeries], title: str):
    """n joint rows × one column per run, shared axes (runs side by side)."""
    cols = len(runs)
    fig, axes = plt.subplots(n, cols, figsize=(max(9.0, 5.5 * cols), 2.4 * n + 0.6), sharex=True, sharey="row",
                             squeeze=False)
    fig.suptitle(title)
    for c, r in enumerate(runs):
        axes[0, c].set_title(r.label, fontsize=9)
        axes[-1, c].set_xlabel("t [s]")
    return fig, axes


def fig_intention(runs: list[RunSeries], path: Path) -> Path:
    """Fig. 3: joint position q, estimated intention q̂ and true intention ξ⁻¹(z_Hd); one column per run."""
    n = runs[0].n
    fig, axes = _run_columns(n, runs, "Motion intention and position tracking (joint space)")
    for c, r in enumerate(runs):
        for i in range(n):
            ax = axes[i, c]
            ax.plot(r.t, r.q[:, i], lw=1.0, color="C0", label="q")
            ax.plot(r.t, r.q_hat[:, i], lw=0.8, ls="--", color="C3", label="q̂ (estimated intention)")
            if r.q_true is not None:
                ax.plot(r.t, r.q_true[:, i], lw=0.8, ls=":", color="k", label="true intention ξ⁻¹(z_Hd)")
            if c == 0:
                ax.set_ylabel(f"joint {i + 1} [rad]")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    return _save(fig, path)


def fig_tracking_error(runs: list[RunSeries], path: Path) -> Path:
    """Fig. 4: tracking error q − q̂ [mrad]."""
    n = runs[0].n
    fig, axes = _joint_axes(n, "Position tracking error q − q̂")
    for i, ax in enumerate(axes):
        for r in runs:
            ax.plot(r.t, 1e3 * (r.q[:, i] - r.q_hat[:, i]), lw=0.8, label=r.label)
        ax.set_ylabel(f"e{i + 1} [mrad]")
        ax.axvspan(runs[0].t[0], runs[0].t[0] + runs[0].settle_s, color="0.9", zorder=-1)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


PAPER_TORQUE_BOUND_NM = 4.0
"""The paper's Fig. 5 claim: joint torque restrained to no more than 4 N·m."""


def fig_torque(runs: list[RunSeries], path: Path) -> Path:
    """Fig. 5: joint-side torque command γ·u and measured τ_s [N·m]; one column per run."""
    n = runs[0].n
    fig, axes = _run_columns(n, runs, "Joint torque: command γ·u and torque sensor τ_s")
    for c, r in enumerate(runs):
        for i in range(n):
            ax = axes[i, c]
            ax.plot(r.t, r.effort[:, i], lw=0.6, color="C0", label="γ·u (command)")
            ax.plot(r.t, r.tau_s[:, i], lw=0.6, color="C1", label="τ_s (sensor)")
            for sign in (1, -1):
                ax.axhline(sign * PAPER_TORQUE_BOUND_NM, color="k", lw=0.5, ls="--",
                           label="paper: ±4 N·m" if sign > 0 else None)
            if c == 0:
                ax.set_ylabel(f"joint {i + 1} [N·m]")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    return _save(fig, path)


def fig_force(runs: list[RunSeries], path: Path) -> Path:
    """Fig. 6: interaction force |f| and its components [N]; one row per run, shared axes; with an
    estimated force also |f̂| (what was published on ``wrench``) and the RMS of f̂ − f."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(9, 2.4 * len(runs) + 0.8), sharex=True, sharey=True,
                             squeeze=False)
    fig.suptitle("Interaction force on the handle")
    for ax, r in zip(axes[:, 0], runs):
        for k, name in enumerate("xyz"):
            if np.any(r.force[:, k] != 0):
                ax.plot(r.t, r.force[:, k], lw=0.5, alpha=0.6, color=f"C{k + 1}", label=f"f_{name}")
        ax.plot(r.t, np.linalg.norm(r.force, axis=1), lw=0.8, color="C0", label="|f|")
        if r.force_estimate is not None:      # no handle sensor: f̂ (published on wrench) against the true f
            err = r.force_estimate - r.force
            ax.plot(r.t, np.linalg.norm(r.force_estimate, axis=1), lw=0.6, ls="--", color="C4",
                    label=f"|f̂| (estimated; |f̂ − f| RMS {np.sqrt(np.mean(np.sum(err * err, axis=1))):.3f} N)")
        ax.axhline(0.1, color="k", lw=0.6, ls="--", label="0.1 N (paper)")
        ax.set_ylabel("force [N]")
        ax.set_title(r.label, fontsize=9)
    axes[0, 0].legend(fontsize=7, ncol=5, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    return _save(fig, path)


def fig_weights(runs: list[RunSeries], path: Path) -> Path | None:
    """Fig. 7: critic weight vectors Ŵ_ic over time (runs with a critic only)."""
    with_w = [r for r in runs if r.weights]
    if not with_w:
        return None
    n = with_w[0].n
    fig, axes = plt.subplots(n, len(with_w), figsize=(6 * len(with_w), 2.4 * n + 0.6), squeeze=False, sharex=True)
    fig.suptitle("Critic weights Ŵ_ic")
    for c, r in enumerate(with_w):
        for i in range(n):
            ax = axes[i, c]
            ax.plot(r.t, r.weights[i], lw=0.6)
            ax.set_title(f"{r.label}: joint {i + 1}", fontsize=8)
            drift = float(np.max(np.abs(r.weights[i] - r.weights[i][:1]))) if len(r.weights[i]) else 0.0
            ax.text(0.99, 0.02, f"max |Ŵ(t) − Ŵ(0)| = {drift:.3g}", transform=ax.transAxes, ha="right",
                    va="bottom", fontsize=7)
        axes[-1, c].set_xlabel("t [s]")
    return _save(fig, path)


def write_figures(runs: list[RunSeries], out_dir: Path, prefix: str = "") -> list[Path]:
    """All figures into ``out_dir``; returns the PNG paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [
        fig_intention(runs, out_dir / f"{prefix}intention.png"),
        fig_tracking_error(runs, out_dir / f"{prefix}tracking_error.png"),
        fig_torque(runs, out_dir / f"{prefix}torque.png"),
        fig_force(runs, out_dir / f"{prefix}force.png"),
    ]
    w = fig_weights(runs, out_dir / f"{prefix}critic_weights.png")
    return paths + ([w] if w else [])
