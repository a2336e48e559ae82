"""Command authority in a running graph (issue 14): a rogue node copies each joint_states stamp
into joint_1/effort_command with effort 1e9 during a lockstep run. Its commands are refused,
counted and reported (ERROR), and the run is exactly the run without it (plant states equal
the in-process run's to 1e-9)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from graph_support import PROBES, PYTHON, probe_result, run_in_private_netns

from mrm_common import topics as T
from mrm_common.bag import read_series
from mrm_common.ros.scenario_select import node_scenario
from mrm_tools.lockstep import run_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DURATION = 0.3


def in_process_positions(scenario: str, duration: float) -> dict[int, np.ndarray]:
    q: dict[int, np.ndarray] = {}

    class Observer:
        def on_cycle(self, k, js, wr, intent, outs, truth):
            q[int(js.stamp_ns)] = np.array(js.position)

    run_scenario(node_scenario(scenario, duration=duration), observer=Observer())
    return q


def test_rogue_commands_are_refused_reported_and_change_nothing(tmp_path):
    out = tmp_path / "run"
    cp = run_in_private_netns([PYTHON, str(PROBES / "rogue.py"), "nominal", str(out), str(DURATION)], timeout=200)
    r = probe_result(cp)
    assert r["bridge_exit"] == 0, (r["bridge"] and r["bridge"]["message"], r.get("nodes"), r.get("logs"))
    assert r["seen_before_enable"], "the bridge's graph watch never listed the rogue"
    sent = int(re.search(r"sent=(\d+)", r["rogue_output"][0]).group(1))
    b = r["bridge"]
    assert sent > 100
    assert b["level"] == 2 and "joint_1" in b["message"] and "/rogue" in b["message"]
    assert b["values"]["command_authority"] == "signed"
    refused = int(b["values"]["joint_1_refused_unauthorised"])
    assert refused >= sent * 0.9, (refused, sent)          # the last diagnostics may predate the last few
    assert "/rogue" in b["values"]["joint_1_foreign_publishers"]
    # the plant saw only the controllers' commands: the run equals the in-process run
    ref = in_process_positions("nominal", DURATION)
    js = read_series(out / "bag", [T.JOINT_STATES.name])[T.JOINT_STATES.name]
    q = np.asarray(js.fields["position"], dtype=float)
    assert len(js) == len(ref)
    worst = max(float(np.max(np.abs(q[k] - ref[int(t)]))) for k, t in enumerate(js.stamp_ns))
    assert worst <= 1e-9, worst
