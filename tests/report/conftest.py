"""Fixtures of the report tests: short fuzzy_nzsg and actor_critic lockstep bags."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "replay"))  # the shared bag helper
from replay_bags import record_sim_bag  # noqa: E402


@pytest.fixture(scope="session")
def two_bags(tmp_path_factory) -> tuple[Path, Path]:
    """0.6 s nominal runs of fuzzy_nzsg and actor_critic (settle 0.15 s)."""
    root = tmp_path_factory.mktemp("report")
    return (record_sim_bag(root / "fz" / "bag", duration_s=0.6),
            record_sim_bag(root / "ac" / "bag", duration_s=0.6, controller="actor_critic"))
