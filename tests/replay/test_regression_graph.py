"""Graph regression: fresh intention_estimator + joint_controller processes recompute a lockstep bag.

Runs only inside the private network namespace (``bash scripts/in_netns.sh .venv/bin/python -m
pytest tests/replay``).
"""

from __future__ import annotations

import pytest
from replay_bags import record_sim_bag
from test_regression import _copy_bag

from mrm_common import messages as msg

from mrm_common import message_decoding as MD
from mrm_tools.nodes.regression_graph import regress_bag_graph

pytestmark = pytest.mark.ros


def test_real_nodes_reproduce_the_recorded_commands(sim_bag, ros_env):
    report = regress_bag_graph(sim_bag, ready_timeout_s=30.0)
    print("\n" + report.summary())
    assert report.variant == "graph"
    assert report.passed, report.summary()
    assert [j.compared for j in report.joints] == [300, 300]
    assert report.intention_max_abs_diff_rad <= 1e-12


def test_actor_critic_players_without_neighbours(ros_env, tmp_path):
    bag = record_sim_bag(tmp_path / "ac", controller="actor_critic", duration_s=0.2)
    report = regress_bag_graph(bag, ready_timeout_s=30.0)
    assert report.passed and report.controller == "actor_critic", report.summary()


def test_graph_regression_can_fail(sim_bag, ros_env, tmp_path):
    target = 200_000_000

    def edit(topic: str, t: int, data: bytes) -> bytes:
        if topic == "/mrm/joint_1/effort_command" and t == target:
            c = MD.effort_command_from_cdr(data)
            return msg.encode_joint_state(c.stamp_ns, ["joint_1"], effort=[c.effort - 1e-3])
        return data

    report = regress_bag_graph(_copy_bag(sim_bag, tmp_path / "tampered", edit), ready_timeout_s=30.0)
    assert not report.passed
    assert report.joints[0].worst_stamp_ns == target and abs(report.joints[0].max_abs_diff_nm - 1e-3) < 1e-9
