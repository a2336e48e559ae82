"""``mrm bench``: run the benchmark sections and print one table per section."""

from __future__ import annotations

import importlib
import json
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from mrm_tools.bench import SECTIONS

console = Console()


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 1000 else f"{value:,.0f}"
    return str(value)


def render(rows: list[dict]) -> None:
    """Print rows grouped by section as rich tables (columns = union of keys)."""
    by_section: dict[str, list[dict]] = {}
    for row in rows:
        by_section.setdefault(str(row.get("section", "?")), []).append(row)
    for section, srows in by_section.items():
        cols: list[str] = []
        for r in srows:
            cols += [k for k in r if k != "section" and k not in cols]
        table = Table(title=f"mrm bench: {section}", show_lines=False)
        for c in cols:
            table.add_column(c, justify="left" if c in ("case", "note") else "right")
        for r in srows:
            table.add_row(*(_fmt(r.get(c, "")) for c in cols))
        console.print(table)


def register(app: typer.Typer) -> None:
    @app.command("bench")
    def bench(
        only: Optional[str] = typer.Option(None, help=f"comma-separated sections of: {', '.join(SECTIONS)}"),
        quick: bool = typer.Option(False, help="fewer iterations (smoke run)"),
        json_out: Optional[Path] = typer.Option(None, "--json", help="also write all rows to this JSON file"),
    ) -> None:
        """Benchmarks: plant step, lockstep speed, player/estimator step, graph latency, CAN load, recorder."""
        wanted = [s.strip() for s in only.split(",")] if only else list(SECTIONS)
        bad = [s for s in wanted if s not in SECTIONS]
        if bad:
            raise typer.BadParameter(f"unknown section(s) {', '.join(bad)}; choose from {', '.join(SECTIONS)}")
        rows: list[dict] = []
        for section in wanted:
            try:
                mod = importlib.import_module(f"mrm_tools.bench.{section}")
            except ModuleNotFoundError as exc:
                if exc.name == f"mrm_tools.bench.{section}":
                    console.print(f"[yellow]section {section}: not available in this build[/yellow]")
                    continue
                raise
            t0 = time.perf_counter()
            console.print(f"[bold]running {section} …[/bold]")
            got = mod.run(quick=quick)
            rows += got
            render(got)
            console.print(f"[dim]{section}: {time.perf_counter() - t0:.1f} s[/dim]")
        if json_out:
            json_out.write_text(json.dumps(rows, indent=2))
            console.print(f"rows written to {json_out}")
