"""Shared by the probe scripts (run inside a private network namespace by tests/graph)."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from mrm_tools.launcher import LaunchPlan
from mrm_tools.launcher_node import GraphSession


def result(data: dict) -> None:
    """Print the probe's findings as the line tests/graph/graph_support.probe_result reads."""
    print("RESULT " + json.dumps(data, default=float), flush=True)


def session(scenario: str, lockstep: bool = False, record: bool = False, duration: float = 0.0,
            out: str | None = None, bridge: dict | None = None, rt_priority: int = 10, **kw) -> GraphSession:
    """A GraphSession in a temp folder, quiet, fast diagnostics; SCHED_FIFO where permitted so
    that the other work of a loaded CI machine does not trip the watchdog by accident."""
    out = out or tempfile.mkdtemp(prefix="mrm_probe_")
    plan = LaunchPlan(scenario=scenario, out_dir=out, lockstep=lockstep, record=record, duration=duration,
                      echo=False, bridge_params=dict(bridge or {}),
                      node_params={"/**": {"diagnostics_period_s": 0.1}}, rt_priority=rt_priority, **kw)
    return GraphSession(plan)


def wait_diag(op, name: str, pred, timeout: float = 5.0, after: float = 0.0):
    """Spin until the newest /diagnostics status of ``name`` received after ``after`` satisfies ``pred``."""
    found = {}

    def ok() -> bool:
        d = op.diagnostics.get(name)
        if d is None or d[0] < after:
            return False
        if pred(d):
            found["d"] = d
            return True
        return False

    op.spin_for(timeout, ok)
    return found.get("d")


def tail_logs(out: Path, n: int = 20) -> dict[str, list[str]]:
    return {p.stem: p.read_text().splitlines()[-n:] for p in (out / "logs").glob("*.log")}


def now() -> float:
    return time.monotonic()
