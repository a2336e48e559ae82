"""``mrm results``: run every scenario × controller in lockstep and write ``docs/results.md``.

The table per scenario and controller: tracking RMS/peak vs q̂ and vs the true intention,
peak motor torque, peak τ_s, interaction-force peak/RMS/fraction ≤ 0.1 N, chattering
(total variation of the joint-side torque command per second), critic-weight drift over
the last quarter, guard fallbacks and the lockstep speed; then the issue-3 acceptance
checks, the learning study (cold start, 2 s windows) and the model-mismatch study (issue 10:
pd_comp on the nominal and on the true model, fuzzy_nzsg with and without learning, actor_critic;
last 10 s of 30 s runs). Also writes ``results.json``.
"""

from __future__ import annotations

import json
import subprocess
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from mrm_tools.results_report import CONTROLLERS, SCENARIOS, VARIANTS, render_markdown


class _WrenchLog:
    """Cycle observer keeping the published wrench and the true force (f̂ error of estimated-force runs)."""

    def __init__(self) -> None:
        self.published: list = []
        self.true: list = []

    def on_cycle(self, k, js, wr, intent, outs, truth) -> None:
        self.published.append(wr.force)
        self.true.append(truth.f)


def run_one(scenario: str, controller: str, duration: float | None) -> dict:
    """One lockstep run → metrics + per-2 s window RMS + last-5 s RMS + last-10 s tracking and force RMS.

    ``controller`` may name a variant (:data:`mrm_tools.results_report.VARIANTS`), e.g.
    ``pd_comp@true`` (the controllers' model is the true plant) or ``fuzzy_nzsg@alpha0`` (learning off)
    or ``fuzzy_nzsg@estimated`` (no handle sensor: f̂ on ``wrench``; such a run also reports
    ``force_estimate_error_rms_n``, the RMS of |f̂ − f| after the settle time).
    """
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_common.scenario import load_scenario
    from mrm_tools.lockstep import run_scenario
    from mrm_tools.metrics import windowed_rms_mrad

    name, extra = VARIANTS.get(controller, (controller, {}))
    over = {"controller.name": name, **extra}
    if duration is not None:
        over["duration_s"] = duration
        over["settle_s"] = min(2.0, 0.25 * duration)
    sc = load_scenario(scenario, over)
    log = _WrenchLog() if sc["human"]["force_source"] == "estimated" else None
    run = run_scenario(sc, observer=log)
    s = run.series
    if log is not None:
        k0 = int(round(sc["settle_s"] * sc.rate_hz))
        err = np.asarray(log.published[k0:]) - np.asarray(log.true[k0:])
        run.metrics["force_estimate_error_rms_n"] = float(np.sqrt(np.mean(np.sum(err * err, axis=1))))
    t = s.t

    def last(seconds: float) -> tuple[float, float]:
        sel = t >= t[-1] - seconds
        e = (s.q - s.q_hat)[sel]
        if not e.size:
            return float("nan"), float("nan")
        return (float(1e3 * np.sqrt(np.mean(np.square(e)))),
                float(np.sqrt(np.mean(np.sum(np.square(s.force[sel]), axis=1)))))

    last10_rms, last10_force = last(10.0)
    # the identifier's weights (the learned mismatch, docs/algorithm.md D9) at the end of each 2 s window
    ident = []
    ends = [int(np.searchsorted(t, x)) for x in np.arange(2.0, t[-1] + 1e-9, 2.0)]
    for p, w in zip(run.players, s.weights):
        k = len(getattr(getattr(p, "identifier", None), "theta", ()))
        w = np.asarray(w)
        if k and w.ndim == 2 and len(w):
            ident.append([[round(float(x), 4) for x in w[min(i, len(w) - 1), -k:]] for i in ends])
    return {
        "scenario": sc.name, "controller": controller, "metrics": run.metrics,
        "windows_mrad": windowed_rms_mrad(s, 2.0),
        "last5_rms_mrad": last(5.0)[0], "last10_rms_mrad": last10_rms, "last10_force_rms_n": last10_force,
        "identifier_windows": ident,
        "realtime_factor": run.realtime_factor, "duration_s": sc["duration_s"], "rate_hz": sc.rate_hz,
        "description": sc["description"].strip(),
    }


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def register(app: typer.Typer) -> None:
    @app.command("results")
    def results(
        out: Path = typer.Option(Path("docs/results.md"), "--out", help="Markdown file to write"),
        only: Optional[str] = typer.Option(None, help="comma-separated scenario names (default: all)"),
        duration: Optional[float] = typer.Option(None, "--duration", help="override every run's duration [s] (smoke)"),
        jobs: int = typer.Option(1, "--jobs", min=1, max=16, help="runs in parallel (processes)"),
    ) -> None:
        """Run every scenario × controller (lockstep) and regenerate docs/results.md (+ results.json)."""
        wanted = [s.strip() for s in only.split(",")] if only else list(SCENARIOS)
        unknown = [s for s in wanted if s not in SCENARIOS]
        if unknown:
            raise typer.BadParameter(f"unknown scenario(s) {', '.join(unknown)}; choose from {', '.join(SCENARIOS)}")
        todo = [(s, c) for s in wanted for c in SCENARIOS[s]]
        typer.echo(f"mrm results: {len(todo)} runs ({', '.join(wanted)}), {jobs} job(s)")
        t0 = time.perf_counter()
        rows: list[dict] = []
        if jobs == 1:
            for s, c in todo:
                rows.append(run_one(s, c, duration))
                typer.echo(f"  {s:<24} {c:<13} {rows[-1]['realtime_factor']:5.1f}× real time")
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futs = [pool.submit(run_one, s, c, duration) for s, c in todo]
                for (s, c), f in zip(todo, futs):
                    rows.append(f.result())
                    typer.echo(f"  {s:<24} {c:<13} {rows[-1]['realtime_factor']:5.1f}× real time")
        wall = time.perf_counter() - t0
        meta = {"commit": _git_commit(), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                "wall_s": wall, "duration_override_s": duration, "controllers": list(CONTROLLERS)}
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(render_markdown(rows, meta))
        out.with_suffix(".json").write_text(json.dumps({"meta": meta, "runs": rows}, indent=1, allow_nan=True))
        typer.echo(f"wrote {out} and {out.with_suffix('.json')} in {wall:.0f} s")
