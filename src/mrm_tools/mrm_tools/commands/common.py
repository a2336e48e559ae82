"""Options and helpers shared by the run commands (sim, launch, can-bench)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from mrm_common.scenario import Scenario
from mrm_tools.metrics import metrics_table_rows

console = Console(width=None if Console().is_terminal else 140)

ControllerOpt = typer.Option(None, "--controller", help="override the scenario's controller (fuzzy_nzsg, actor_critic, pd, pd_comp)")
SeedOpt = typer.Option(None, "--seed", help="override the scenario's seed")
def _duration(value: float | None) -> float | None:
    import math

    if value is not None and not (math.isfinite(value) and value > 0.0):
        raise typer.BadParameter(f"must be a run length > 0 s, got {value}")
    return value


DurationOpt = typer.Option(None, "--duration", callback=_duration, help="override the scenario's duration [s] (> 0)")


def _namespace(value: str) -> str:
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_common.errors import ParameterError
    from mrm_common.topics import normalize_namespace

    try:
        return normalize_namespace(value)
    except ParameterError as exc:
        raise typer.BadParameter(str(exc)) from None


NamespaceOpt = typer.Option("/mrm", "--namespace", callback=_namespace,
                            help="ROS namespace of the graph's topics (two robots in one domain: one each)")


def scenario_with_overrides(path: str, controller: Optional[str], seed: Optional[int], duration: Optional[float]) -> Scenario:
    """Load a scenario applying the common run-command overrides (validated like the file).

    The same rule as the nodes and ``mrm launch`` (:func:`mrm_common.ros.scenario_select.node_scenario`),
    so ``mrm sim`` and the graph compute their metrics over the same window.
    """
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_common.ros.scenario_select import node_scenario

    sc = node_scenario(path, controller or "", -1 if seed is None else seed, duration or 0.0)
    if duration is not None and sc["settle_s"] == 0.0:
        console.print(f"[yellow]--duration {duration:g} s is not longer than the scenario's settle time: "
                      "metrics use every sample[/yellow]")
    return sc


def default_out_dir(sc: Scenario, kind: str) -> Path:
    """``runs/<scenario>_<controller>_<kind>`` under the current directory."""
    return Path("runs") / f"{sc.name}_{sc['controller']['name']}_{kind}"


def print_metrics(metrics: list[dict], title: str = "metrics (after settle)") -> None:
    """Print the standard metrics table."""
    head, rows = metrics_table_rows(metrics)
    table = Table(title=title)
    for h in head:
        table.add_column(h, justify="left" if h in ("metric", "unit") else "right")
    for r in rows:
        table.add_row(*r)
    console.print(table)


def write_metrics_json(path: Path, metrics: dict, extra: dict | None = None) -> None:
    """``metrics.json`` next to the bag."""
    data = dict(metrics)
    if extra:
        data.update(extra)
    path.write_text(json.dumps(data, indent=2, allow_nan=True))
