"""Fixtures of the replay tests: a short lockstep bag."""

from __future__ import annotations

from pathlib import Path

import pytest
from replay_bags import record_sim_bag


@pytest.fixture(scope="session")
def sim_bag(tmp_path_factory) -> Path:
    """A 0.3 s nominal fuzzy_nzsg lockstep bag (300 cycles at 1 kHz)."""
    return record_sim_bag(tmp_path_factory.mktemp("replay") / "bag")
