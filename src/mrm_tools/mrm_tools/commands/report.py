"""``mrm report BAG [BAG …] --out DIR``: paper-style figures, metrics and windowed RMS on one page."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from mrm_tools.commands.common import console


def register(app: typer.Typer) -> None:
    @app.command("report")
    def report(
        bags: List[Path] = typer.Argument(..., help="one or more bag directories (runs side by side)"),
        out: Path = typer.Option(Path("report"), "--out", help="output folder (figures/, report.md|html, metrics.json)"),
        fmt: str = typer.Option("md", "--format", help="md or html"),
        label: Optional[List[str]] = typer.Option(None, "--label", help="legend label per bag (repeat, in bag order)"),
        window: float = typer.Option(2.0, "--window", help="window of the windowed tracking RMS [s]"),
        title: Optional[str] = typer.Option(None, "--title", help="page title"),
    ) -> None:
        """Figures like the paper's Figs. 3-7, the metrics table and windowed tracking RMS, as one page."""
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_tools.report import make_report

        result = make_report(bags, out, fmt, label or None, window, title)
        for p in result.figures:
            console.print(f"figure: {p}")
        console.print(f"page:   {result.page}")
