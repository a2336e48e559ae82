"""The short load test (``mrm bench --only realtime`` in small): the composed graph in real time
with a normal-priority CPU hog and an rclpy observer, and in lockstep. Asserts that the bag holds
every message the publishers counted and that no safety stop happened — not timing (that is the
benchmark's job, docs/benchmarks.md)."""

from __future__ import annotations

import random
import struct

import pytest

from graph_support import HERE, _netns_ok
from mrm_bringup.graph_description import describe_graph
from mrm_tools.bench.realtime import run_case
from mrm_tools.bench.realtime_run import RealtimeSpec

SCENARIO = str(HERE / "data" / "graph200.yaml")


@pytest.fixture(autouse=True)
def _needs_netns():
    if not _netns_ok():
        pytest.skip("needs a private network namespace (unshare -n)")


@pytest.mark.slow
def test_composed_real_time_under_load_loses_nothing_and_never_stops(tmp_path):
    """... with the live view on and a Foxglove client watching it (the view takes nothing from the bag)."""
    r = run_case(RealtimeSpec(SCENARIO, 3.0, str(tmp_path / "rt"), composed=True, hogs=1, observer=True,
                              rt_priority=10, domain_id=random.randint(1, 100), view=True))
    assert r["exit_code"] == 0, r
    comp = r["completeness"]
    assert comp["complete"], comp
    cycles = r["bridge"]["cycles"]
    js = comp["topics"]["/mrm/joint_states"]
    # every joint_states the bridge published is in the bag (missed ticks publish nothing)
    assert js["recorded"] == js["published"] == cycles - r["bridge"]["missed_cycles"]
    assert set(comp["cycle_topics"]) == set(describe_graph(2).cycle_topics())
    assert r["safety"]["safety_stops"] == 0, r["safety"]
    assert "enabled" in r["safety"]["supervisor_states"]
    assert r["observer"]["count"] > 0  # the outside subscriber got joint_states over DDS
    assert r["view"]["error"] == "" and r["view"]["counts"]["/tf"] > 0, r["view"]  # the view's client got frames
    # the composed process reports each node's own CPU
    assert {"sim_bridge", "joint_1_controller", "joint_2_controller", "intention_estimator"} <= \
        set(r["callback_percent"])


@pytest.mark.slow
def test_composed_lockstep_bag_runs_on_the_run_clock(tmp_path):
    from mrm_common.bag import iter_raw
    from mrm_tools.launcher import BAG_DIR, LaunchPlan, launch
    from mrm_tools.commands.launch import completeness
    from mrm_tools.launcher import plan_scenario

    out = tmp_path / "ls"
    plan = LaunchPlan(scenario=SCENARIO, out_dir=str(out), lockstep=True, duration=1.0, composed=True, echo=False,
                      domain_id=random.randint(1, 100))
    assert launch(plan) == 0
    check = completeness(plan, plan_scenario(plan))
    assert check.complete, check.summary()
    js = list(iter_raw(out / BAG_DIR, ["/mrm/joint_states"]))
    assert len(js) == 200  # 1 s at 200 Hz
    # log time = the run's clock (the newest /clock), not the wall clock: within one period of the stamp
    for raw in js:
        sec, nsec = struct.unpack_from("<iI", bytes(raw.data), 4)
        stamp = sec * 1_000_000_000 + nsec
        assert stamp - 5_000_000 <= raw.log_time_ns <= stamp + 5_000_000, (stamp, raw.log_time_ns)
