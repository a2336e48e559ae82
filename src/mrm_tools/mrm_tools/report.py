"""``mrm report``: bags → one Markdown or HTML page with the paper-style figures and tables.

For one or more contract bags it writes, into ``out_dir``:

* ``figures/*.png`` — Figs. 3-7 of the paper (intention vs position, tracking error, joint
  torque, interaction force, critic weights) with all runs side by side
  (:func:`mrm_tools.figures.write_figures`), plus the windowed tracking RMS;
* ``report.md`` or ``report.html`` — what each run is (from its ``run_info``), the figures
  (embedded by relative path), the metrics table (:func:`mrm_tools.metrics.metrics_table_rows`)
  and the tracking RMS per window;
* ``metrics.json`` — the metrics of every run.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mrm_common.errors import BagError, ConfigError
from mrm_tools.bag_series import series_from_bag
from mrm_tools.metrics import compute_metrics, metrics_table_rows, windowed_rms_mrad
from mrm_tools.series import RunSeries

FORMATS = ("md", "html")
FIGURE_CAPTIONS = {
    "intention": "Fig. 3 — joint position q, estimated intention q̂ (dashed) and true intention ξ⁻¹(z_Hd) (dotted)",
    "tracking_error": "Fig. 4 — tracking error q − q̂ (grey: settle time, not in the metrics)",
    "torque": "Fig. 5 — joint-side torque command γ·u (solid) and torque sensor τ_s (dotted)",
    "force": "Fig. 6 — interaction force |f| on the handle; the paper's comfort level 0.1 N dashed",
    "critic_weights": "Fig. 7 — critic weights Ŵ_ic of each joint",
    "windowed_rms": "Tracking RMS vs q̂ per window (all joints pooled), after the settle time",
}


@dataclass
class ReportResult:
    """What :func:`make_report` wrote."""

    page: Path
    figures: list[Path]
    metrics: list[dict]
    windowed_rms: list[list[float]]


def unique_labels(labels: Sequence[str], bags: Sequence[Path]) -> list[str]:
    """Labels made unique by appending the bag's parent folder name (then an index) to repeats."""
    out: list[str] = []
    for label, bag in zip(labels, bags):
        candidate = label
        if labels.count(label) > 1:
            parent = bag.parent.name if bag.name == "bag" else bag.name
            candidate = f"{label} ({parent})"
        k = 2
        base = candidate
        while candidate in out:
            candidate = f"{base} #{k}"
            k += 1
        out.append(candidate)
    return out


def load_runs(bags: Sequence[Path | str], labels: Sequence[str] | None = None) -> list[RunSeries]:
    """RunSeries of each bag, with unique labels; all runs must have the same number of joints.

    Raises:
        BagError: a bag cannot be read, or the runs' joint counts differ.
        ConfigError: ``labels`` has another length than ``bags``.
    """
    bags = [Path(b) for b in bags]
    if not bags:
        raise ConfigError("BAG", "give at least one bag")
    if labels is not None and len(labels) != len(bags):
        raise ConfigError("--label", f"{len(labels)} labels for {len(bags)} bags")
    runs = [series_from_bag(b, labels[i] if labels else None) for i, b in enumerate(bags)]
    for r, name in zip(runs, unique_labels([r.label for r in runs], [Path(b) for b in bags])):
        r.label = name
    joints = {r.n for r in runs}
    if len(joints) > 1:
        raise BagError("the runs have different joint counts ("
                       + ", ".join(f"{r.label}: {r.n}" for r in runs) + "); report them separately")
    return runs


def fig_windowed_rms(runs: list[RunSeries], windows: list[list[float]], window_s: float, path: Path) -> Path:
    """Tracking RMS per window [mrad], one line per run."""
    from mrm_tools.figures import plt  # deliberate: matplotlib (heavy) only when a figure is drawn

    fig, ax = plt.subplots(1, 1, figsize=(9, 3.2))
    for r, w in zip(runs, windows):
        if w:
            centres = r.t[0] + r.settle_s + window_s * (np.arange(len(w)) + 0.5)
            ax.plot(centres, w, marker="o", lw=1.0, label=r.label)
    ax.set_xlabel("t [s] (window centre)")
    ax.set_ylabel("RMS [mrad]")
    ax.set_title(f"Tracking RMS vs q̂ per {window_s:g} s window")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    if any(windows):
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, f"runs shorter than one {window_s:g} s window after settle", transform=ax.transAxes,
                ha="center")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run_facts(run: RunSeries) -> dict[str, str]:
    """A few facts about a run for the page (bag, mode, scenario, controller, duration, samples)."""
    m = run.meta
    return {
        "label": run.label,
        "bag": str(m.get("bag", "")),
        "mode": str(m.get("mode") or "-"),
        "scenario": str(m.get("scenario") or "-"),
        "controller": str(m.get("controller") or "-"),
        "duration_s": f"{float(run.t[-1] - run.t[0]):.3f}" if len(run.t) > 1 else "0",
        "cycles": str(len(run.t)),
        "settle_s": f"{run.settle_s:g}",
    }


def _md_table(head: list[str], rows: list[list[str]]) -> str:
    def esc(cell: object) -> str:
        return str(cell).replace("|", "\\|")

    lines = ["| " + " | ".join(esc(h) for h in head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _html_table(head: list[str], rows: list[list[str]]) -> str:
    h = "".join(f"<th>{html.escape(str(c))}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _windowed_table(runs: list[RunSeries], windows: list[list[float]], window_s: float) -> tuple[list[str], list[list[str]]]:
    n = max((len(w) for w in windows), default=0)
    head = ["window"] + [r.label for r in runs]
    rows = []
    for k in range(n):
        a = k * window_s
        rows.append([f"{a:g}-{a + window_s:g} s after settle"]
                    + [f"{w[k]:.3g}" if k < len(w) else "-" for w in windows])
    return head, rows


def render_page(fmt: str, title: str, runs: list[RunSeries], figures: list[Path], out_dir: Path,
                metrics: list[dict], windows: list[list[float]], window_s: float) -> str:
    """The page text; figures are referenced relative to ``out_dir``."""
    facts = [run_facts(r) for r in runs]
    fhead = list(facts[0].keys())
    frows = [[f[k] for k in fhead] for f in facts]
    mhead, mrows = metrics_table_rows(metrics)
    whead, wrows = _windowed_table(runs, windows, window_s)
    rel = [(p.relative_to(out_dir).as_posix(), FIGURE_CAPTIONS.get(p.stem, p.stem)) for p in figures]
    if fmt == "md":
        parts = [f"# {title}", "", "## Runs", "", _md_table(fhead, frows), "", "## Metrics (after settle)", "",
                 _md_table(mhead, mrows), "", "Per-joint values: joint 1 / joint 2 / …", "",
                 f"## Tracking RMS per {window_s:g} s window [mrad]", "", _md_table(whead, wrows), "", "## Figures", ""]
        for src, cap in rel:
            parts += [f"![{cap}]({src})", "", f"*{cap}*", ""]
        return "\n".join(parts)
    t = html.escape(title)
    figs = "".join(f'<figure><img src="{html.escape(src)}" alt="{html.escape(cap)}">'
                   f"<figcaption>{html.escape(cap)}</figcaption></figure>" for src, cap in rel)
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
             "font-size:90%}th{background:#eee}img{max-width:100%}figure{margin:1.5em 0}")
    return (f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{t}</title><style>{style}</style></head>"
            f"<body><h1>{t}</h1><h2>Runs</h2>{_html_table(fhead, frows)}<h2>Metrics (after settle)</h2>"
            f"{_html_table(mhead, mrows)}<p>Per-joint values: joint 1 / joint 2 / …</p>"
            f"<h2>Tracking RMS per {window_s:g} s window [mrad]</h2>{_html_table(whead, wrows)}"
            f"<h2>Figures</h2>{figs}</body></html>\n")


def make_report(bags: Sequence[Path | str], out_dir: Path | str, fmt: str = "md", labels: Sequence[str] | None = None,
                window_s: float = 2.0, title: str | None = None) -> ReportResult:
    """Read the bags, write the figures, the page and metrics.json into ``out_dir``.

    Raises:
        ConfigError: unknown ``fmt`` or a non-positive ``window_s``.
        BagError: a bag cannot be read or the runs do not fit together.
    """
    _check_options(fmt, window_s)
    return report_runs(load_runs(bags, labels), out_dir, fmt, window_s, title)


def _check_options(fmt: str, window_s: float) -> None:
    if fmt not in FORMATS:
        raise ConfigError("--format", f"unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")
    if not window_s > 0:
        raise ConfigError("--window", f"must be > 0 s, got {window_s!r}")


def report_runs(runs: list[RunSeries], out_dir: Path | str, fmt: str = "md", window_s: float = 2.0,
                title: str | None = None) -> ReportResult:
    """:func:`make_report` for runs already read (``mrm launch --report``: the bag it just read for its metrics).

    Raises:
        ConfigError: unknown ``fmt`` or a non-positive ``window_s``.
    """
    _check_options(fmt, window_s)
    from mrm_tools.figures import write_figures  # deliberate: matplotlib (heavy) only when figures are asked for

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    metrics = [compute_metrics(r) for r in runs]
    windows = [windowed_rms_mrad(r, window_s) for r in runs]
    fig_dir = out_dir / "figures"
    figures = write_figures(runs, fig_dir)
    figures.append(fig_windowed_rms(runs, windows, window_s, fig_dir / "windowed_rms.png"))
    title = title or "mrm report: " + " vs ".join(r.label for r in runs)
    page = out_dir / f"report.{fmt}"
    page.write_text(render_page(fmt, title, runs, figures, out_dir, metrics, windows, window_s), encoding="utf-8")
    (out_dir / "metrics.json").write_text(json.dumps({"runs": metrics, "windowed_rms_mrad": windows,
                                                      "window_s": window_s}, indent=2, allow_nan=True))
    return ReportResult(page, figures, metrics, windows)
