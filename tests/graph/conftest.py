"""Fixtures of the graph tests; the helpers themselves live in graph_support.py (importable by name)."""

from __future__ import annotations

import pytest

from graph_support import run_in_private_netns  # noqa: F401  (re-exported for older imports)


@pytest.fixture
def netns_run():
    """The :func:`run_in_private_netns` helper as a fixture."""
    return run_in_private_netns


