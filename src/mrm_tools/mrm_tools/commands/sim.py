"""``mrm sim SCENARIO --out DIR``: the lockstep closed loop in one process, recorded."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from mrm_tools.commands.common import (
    ControllerOpt,
    DurationOpt,
    NamespaceOpt,
    SeedOpt,
    console,
    default_out_dir,
    print_metrics,
    scenario_with_overrides,
    write_metrics_json,
)


def register(app: typer.Typer) -> None:
    @app.command("sim")
    def sim(
        scenario: str = typer.Argument(..., help="scenario YAML, or a name under config/scenarios/ (e.g. nominal)"),
        out: Optional[Path] = typer.Option(None, "--out", help="output folder (default runs/<scenario>_<controller>_sim)"),
        controller: Optional[str] = ControllerOpt,
        seed: Optional[int] = SeedOpt,
        duration: Optional[float] = DurationOpt,
        figures: bool = typer.Option(True, help="write PNG figures"),
        bag: bool = typer.Option(True, help="record the contract bag"),
        namespace: str = NamespaceOpt,
    ) -> None:
        """Run a scenario in lockstep in one process: bag + metrics.json + figures."""
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_tools.lockstep import build, run_scenario

        sc = scenario_with_overrides(scenario, controller, seed, duration)
        out_dir = out or default_out_dir(sc, "sim")
        out_dir.mkdir(parents=True, exist_ok=True)
        console.print(f"[bold]mrm sim[/bold] {sc.name}: controller {sc['controller']['name']}, "
                      f"{sc.rate_hz:g} Hz, {sc['duration_s']:g} s, seed {sc['seed']}")
        components = build(sc)
        recorder = None
        if bag:
            # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
            from mrm_tools.sim_recorder import SimRecorder

            recorder = SimRecorder(out_dir / "bag", sc, components, namespace=namespace)
        try:
            run = run_scenario(sc, observer=recorder, progress=True, components=components)
        finally:
            if recorder is not None:
                recorder.close()
        console.print(f"lockstep: {run.wall_s:.2f} s wall for {sc['duration_s']:g} s simulated "
                      f"({run.realtime_factor:.1f}× real time)")
        print_metrics([run.metrics])
        write_metrics_json(out_dir / "metrics.json", run.metrics,
                           {"realtime_factor": run.realtime_factor, "scenario": sc.data})
        learners = [p for p in run.players if getattr(p, "has_critic", False)]
        weights = out_dir / "weights.npz"
        if weights.exists():
            weights.unlink()
        for p in learners:
            p.save_weights(weights)   # one file for the chain (controller.weights_file)
        console.print(f"metrics: {out_dir / 'metrics.json'}")
        if learners:
            console.print(f"weights: {weights}  (reuse with controller.weights_file)")
        if bag:
            console.print(f"bag:     {out_dir / 'bag'}")
        if figures:
            from mrm_tools.figures import write_figures   # matplotlib: ≈ 0.6 s, only when figures are asked for

            for pth in write_figures([run.series], out_dir / "figures"):
                console.print(f"figure:  {pth}")
