"""The live view polls the cyclic topics at the display rate (from its own thread, by wall time) (its cost follows the display, not the
control rate) and still gets every latched message from the executor; display rate 0 spins them."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "graph"))
from graph_support import PYTHON, probe_result, run_in_private_netns  # noqa: E402

pytestmark = [pytest.mark.ros]
PROBE = Path(__file__).parent / "probes" / "view_poll.py"


def test_the_view_takes_joint_states_at_the_poll_rate_not_the_publish_rate():
    r = probe_result(run_in_private_netns([PYTHON, str(PROBE)], timeout=120))
    assert r["published_hz"] > 300, r  # the source really ran fast (the test means something)
    fed = r["fed_hz"].get("/mrm/joint_states", 0.0)
    # polled at 30 Hz of wall time: one sample per poll (a spun subscription took every one: ≈ published_hz)
    assert 0.8 * r["display_hz"] <= fed <= 1.25 * r["display_hz"], r
    assert r["fed"].get("/mrm/robot_description") == 1, r  # latched: from the executor, exactly once


def test_display_rate_zero_still_shows_every_message():
    """``--rate 0`` means every message: then the cyclic topics are spun, not polled (a poll keeps the newest only)."""
    r = probe_result(run_in_private_netns([PYTHON, str(PROBE), "0"], timeout=120))
    fed = r["fed_hz"].get("/mrm/joint_states", 0.0)
    assert fed >= 0.5 * r["published_hz"] and fed > 4.0 * 60.0, r  # polled it would be at most a few × 60 Hz
