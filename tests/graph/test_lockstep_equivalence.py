"""`mrm launch --lockstep` vs the in-process run (same scenario and seed): commands equal to 1e-9.
Also the 3-module chain as a graph with 3 controller nodes (no code change)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from graph_support import run_in_private_netns

from mrm_common.bag import read_series
from mrm_common.ros.scenario_select import node_scenario
from mrm_tools.lockstep import run_scenario

MRM = str(Path(sys.executable).parent / "mrm")


def in_process_commands(scenario: str, duration: float) -> dict[tuple[int, int], float]:
    sc = node_scenario(scenario, duration=duration)
    cmds: dict[tuple[int, int], float] = {}

    class Observer:
        def on_cycle(self, k, js, wr, intent, outs, truth):
            for o in outs:
                cmds[(o.command.joint_index, o.command.stamp_ns)] = o.command.effort

    run_scenario(sc, observer=Observer())
    return cmds


def compare(bag: Path, ref: dict[tuple[int, int], float], n: int, cycles: int) -> float:
    series = read_series(bag)
    worst = 0.0
    for i in range(1, n + 1):
        s = series[f"/mrm/joint_{i}/effort_command"]
        assert len(s) == cycles, f"joint {i}: {len(s)} commands recorded, {cycles} expected"
        effort = np.asarray(s.fields["effort"], dtype=float).reshape(len(s), -1)[:, 0]
        expected = np.array([ref[(i, int(t))] for t in s.stamp_ns])
        worst = max(worst, float(np.max(np.abs(effort - expected))))
    return worst


@pytest.mark.parametrize("deployment", ["--per-process", "--composed"])
def test_mrm_launch_lockstep_equals_in_process(tmp_path, deployment):
    out = tmp_path / "run"
    report = ["--report"] if deployment == "--composed" else []  # the main job's way (scripts/demo.sh)
    cp = run_in_private_netns([MRM, "launch", "nominal", "--lockstep", "--duration", "0.5", "--out", str(out),
                               deployment, *report], timeout=150)
    assert cp.returncode == 0, cp.stdout[-4000:] + cp.stderr[-4000:]
    assert "metrics" in cp.stdout and "tracking RMS" in cp.stdout  # the table is printed
    assert (out / "metrics.json").is_file()
    if report:  # the report of the series the metrics came from: the same figures
        launched = json.loads((out / "metrics.json").read_text())
        reported = json.loads((out / "report" / "metrics.json").read_text())["runs"][0]
        assert reported["track_rms_mrad"] == launched["track_rms_mrad"]
        assert reported["force_rms_n"] == launched["force_rms_n"]
        assert {"tracking_error.png", "force.png", "critic_weights.png"} <= {
            f.name for f in (out / "report" / "figures").iterdir()}
        assert (out / "report" / "report.md").is_file()
    if deployment == "--per-process":  # composed: one process (control_graph) logs for the cycle's nodes
        for name in ("sim_bridge", "joint_1_controller", "joint_2_controller", "intention_estimator", "recorder"):
            assert f"[{name}]" in cp.stdout  # logs prefixed by node name
    info = json.loads((out / "launch.json").read_text())
    # a process killed at the end (-9) dumped its stack first: the log's tail says where it hung
    assert all(code == 0 for code in info["exit_codes"].values()), f"{info['exit_codes']}\n{cp.stdout[-6000:]}"
    worst = compare(out / "bag", in_process_commands("nominal", 0.5), 2, 500)
    assert worst <= 1e-9


def test_three_module_chain_runs_as_graph_with_three_controllers(tmp_path):
    probe = Path(__file__).parent / "probes" / "launch_plan.py"
    out = tmp_path / "chain3"
    cp = run_in_private_netns([sys.executable, str(probe), "chain3", str(out), "0.2", "lockstep"], timeout=150)
    assert cp.returncode == 0, cp.stdout[-4000:] + cp.stderr[-4000:]
    info = json.loads((out / "launch.json").read_text())
    assert sorted(k for k in info["exit_codes"] if k.endswith("_controller")) == \
        ["joint_1_controller", "joint_2_controller", "joint_3_controller"]
    sc = node_scenario("chain3", duration=0.2)
    worst = compare(out / "bag", in_process_commands("chain3", 0.2), 3, sc.n_cycles)
    assert worst <= 1e-9


@pytest.mark.parametrize("deployment", ["--per-process", "--composed"])
def test_real_time_emulated_run_keeps_the_cycle_order_exactly(tmp_path, deployment):
    """Real time (1 kHz, emulated): the players wait for the previous tick's q̂ and neighbour states and
    the emulator for their answers (its time slipping), so every command is the one the cycle order
    gives — a fresh open-loop replay of the bag (mrm_tools.regression) reproduces each to 1e-9, on
    whatever the machine does meanwhile (before the waits, separate processes on a loaded machine used
    q̂ 2-4 ticks old on ~15 % of the cycles and the loop rang up to a compliant stop)."""
    from mrm_tools.regression import regress_bag

    out = tmp_path / "run"
    cp = run_in_private_netns([MRM, "launch", "nominal", "--duration", "1.0", "--out", str(out), deployment],
                              timeout=150)
    assert cp.returncode == 0, cp.stdout[-4000:] + cp.stderr[-4000:]
    r = regress_bag(out / "bag")
    assert r.mode == "graph-realtime" and r.cycles == 1000
    assert r.intention_max_abs_diff_rad <= 1e-9, r.intention_max_abs_diff_rad
    for j in r.joints:
        assert j.compared == 1000 and j.missing_in_bag == 0, vars(j)
        assert j.max_abs_diff_nm <= 1e-9, (vars(j), cp.stdout[-3000:])
