"""Short lockstep bags (the in-process twin of ``mrm sim``) for the replay and report tests."""

from __future__ import annotations

from pathlib import Path

from mrm_tools.sim_recorder import record_lockstep_bag


def record_sim_bag(path: Path, scenario: str = "nominal", duration_s: float = 0.3, controller: str | None = None,
                   prepare=None) -> Path:
    """Run ``scenario`` in lockstep for ``duration_s`` and record the contract bag at ``path``.

    ``prepare(components)`` may change the players before the run (e.g. their initial weights).
    """
    return record_lockstep_bag(path, scenario, duration_s, controller, prepare)
