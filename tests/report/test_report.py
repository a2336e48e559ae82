"""mrm report: the page embeds every figure, its numbers match the bags read independently."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from replay_bags import record_sim_bag
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from mrm_common.errors import BagError, ConfigError
from mrm_tools.report import load_runs, make_report, report_runs, unique_labels

PNG = b"\x89PNG\r\n\x1a\n"
FIGS = {"intention", "tracking_error", "torque", "force", "critic_weights", "windowed_rms"}


def _independent_rms_mrad(bag: Path, settle_s: float) -> np.ndarray:
    """Tracking RMS of q − q̂ per joint after settle, straight from the bag with rosbags."""
    q, qh = {}, {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        conns = [c for c in r.connections if c.topic in ("/mrm/joint_states", "/mrm/intention")]
        for c, _t, raw in r.messages(conns):
            m = r.deserialize(raw, c.msgtype)
            stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
            if c.topic == "/mrm/joint_states":
                q[stamp] = np.array(m.position)
            else:
                qh[stamp] = np.array(m.points[0].positions)
    stamps = sorted(set(q) & set(qh))
    t = (np.array(stamps) - stamps[0]) * 1e-9
    e = np.array([q[s] - qh[s] for s in stamps])[t >= settle_s]
    return 1e3 * np.sqrt(np.mean(e ** 2, axis=0))


def test_markdown_page_embeds_every_figure_and_both_runs(two_bags, tmp_path):
    result = make_report(list(two_bags), tmp_path / "rep", "md", window_s=0.1)
    page = result.page.read_text(encoding="utf-8")
    assert result.page.name == "report.md"
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page)
    assert {Path(link).stem for link in links} == FIGS
    for link in links:
        assert not Path(link).is_absolute()
        data = (result.page.parent / link).read_bytes()
        assert data.startswith(PNG) and len(data) > 5000, link
    for label in ("nominal/fuzzy_nzsg", "nominal/actor_critic"):
        assert label in page
    assert "| tracking RMS vs q̂ | mrad |" in page


def test_metrics_table_matches_an_independent_computation(two_bags, tmp_path):
    result = make_report(list(two_bags), tmp_path / "rep", "md", window_s=0.1)
    page = result.page.read_text(encoding="utf-8")
    row = next(line for line in page.splitlines() if line.startswith("| tracking RMS vs q̂ |"))
    cells = [c.strip() for c in row.strip("|").split("|")][2:]
    for bag, cell in zip(two_bags, cells):
        expected = _independent_rms_mrad(bag, 0.15)
        shown = [float(x) for x in cell.split("/")]
        np.testing.assert_allclose(shown, expected, rtol=5e-3)  # the table shows 3 significant digits
    saved = json.loads((tmp_path / "rep" / "metrics.json").read_text())
    assert [r["label"] for r in saved["runs"]] == ["nominal/fuzzy_nzsg", "nominal/actor_critic"]
    # windowed RMS: 0.45 s after settle in 0.1 s windows; pooled over joints
    assert all(len(w) == 4 for w in saved["windowed_rms_mrad"])


class _Images(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.src: list[str] = []
        self.tables = 0

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.src.append(dict(attrs)["src"])
        self.tables += tag == "table"


def test_html_page(two_bags, tmp_path):
    result = make_report(list(two_bags), tmp_path / "rep", "html", title="A <b> test")
    text = result.page.read_text(encoding="utf-8")
    parser = _Images()
    parser.feed(text)
    assert {Path(s).stem for s in parser.src} == FIGS
    assert all((result.page.parent / s).is_file() for s in parser.src)
    assert parser.tables == 3
    assert "A &lt;b&gt; test" in text  # escaped


def test_bad_arguments(two_bags, tmp_path):
    with pytest.raises(ConfigError, match="format"):
        make_report([two_bags[0]], tmp_path / "x", "pdf")
    with pytest.raises(ConfigError, match="window"):
        make_report([two_bags[0]], tmp_path / "x", "md", window_s=0)
    with pytest.raises(ConfigError, match="label"):
        make_report(list(two_bags), tmp_path / "x", "md", labels=["only one"])
    with pytest.raises(BagError):
        make_report([tmp_path / "missing"], tmp_path / "x")


def test_runs_with_different_joint_counts_are_refused(two_bags, tmp_path):
    chain3 = record_sim_bag(tmp_path / "c3", scenario="chain3", duration_s=0.05)
    with pytest.raises(BagError, match="joint counts"):
        make_report([two_bags[0], chain3], tmp_path / "x")


def test_unique_labels():
    bags = [Path("runs/a/bag"), Path("runs/b/bag"), Path("runs/b/bag")]
    assert unique_labels(["x", "x", "x"], bags) == ["x (a)", "x (b)", "x (b) #2"]
    assert unique_labels(["x", "y"], bags[:2]) == ["x", "y"]


def test_cli(two_bags, tmp_path):
    out = tmp_path / "cli"
    res = subprocess.run([sys.executable, "-m", "mrm_tools.cli", "report", *map(str, two_bags), "--out", str(out),
                          "--format", "html", "--window", "0.2"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr + res.stdout
    assert (out / "report.html").is_file() and "page:" in res.stdout


def test_runs_already_read_give_the_same_report(two_bags, tmp_path):
    """``mrm launch --report``: the series the launcher read, reported without reading the bag again."""
    from_bags = make_report(list(two_bags), tmp_path / "a", "md", window_s=0.1)
    from_runs = report_runs(load_runs(list(two_bags)), tmp_path / "b", "md", window_s=0.1)
    assert from_runs.metrics == from_bags.metrics and from_runs.windowed_rms == from_bags.windowed_rms
    assert [f.name for f in from_runs.figures] == [f.name for f in from_bags.figures]
    with pytest.raises(ConfigError):
        report_runs(load_runs([two_bags[0]]), tmp_path / "c", "pdf")
