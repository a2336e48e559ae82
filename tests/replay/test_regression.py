"""mrm_tools.regression: a lockstep bag reproduces its commands; a tampered bag or other weights do not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from replay_bags import record_sim_bag

from mrm_common import messages as msg

from mrm_common import signal_cdr

from mrm_common import message_decoding as MD
from mrm_common.bag import BagWriter, TopicSpec, iter_raw
from mrm_common.bag.reader import McapScan, mcap_files
from mrm_common.errors import BagError
from mrm_tools.regression import regress_bag
from mrm_tools.replay import bag_topics


def _copy_bag(src: Path, dst: Path, edit=None, drop: set[str] = frozenset()) -> Path:
    """Rewrite a bag message by message; ``edit(topic, log_ns, cdr) -> cdr`` may change messages."""
    topics = bag_topics(src)
    specs = [TopicSpec(t.name, t.msgtype, "transient_local" if t.qos.durability == "transient_local" else "default",
                       t.qos.depth) for t in topics if t.name not in drop]
    with BagWriter(dst, specs) as w:
        for raw in iter_raw(src):
            if raw.topic in drop:
                continue
            data = edit(raw.topic, raw.log_time_ns, raw.data) if edit else raw.data
            w.write(raw.topic, raw.log_time_ns, data, raw.publish_time_ns)
    return dst


def test_lockstep_bag_reproduces_its_commands(sim_bag):
    report = regress_bag(sim_bag)
    assert report.passed, report.summary()
    assert report.cycles == 300 and report.controller == "fuzzy_nzsg"
    assert [j.compared for j in report.joints] == [300, 300]
    assert report.max_abs_diff_nm <= 1e-9
    assert report.intention_max_abs_diff_rad <= 1e-12
    assert "PASS" in report.summary()


def test_actor_critic_bag_reproduces_too(tmp_path):
    bag = record_sim_bag(tmp_path / "ac", controller="actor_critic", duration_s=0.2)
    report = regress_bag(bag)
    assert report.passed and report.controller == "actor_critic", report.summary()


def test_a_changed_command_is_found_at_its_cycle(sim_bag, tmp_path):
    target = 150_000_000  # t = 0.15 s

    def edit(topic: str, t: int, data: bytes) -> bytes:
        if topic == "/mrm/joint_2/effort_command" and t == target:
            c = MD.effort_command_from_cdr(data)
            return msg.encode_joint_state(c.stamp_ns, ["joint_2"], effort=[c.effort + 1e-6])
        return data

    report = regress_bag(_copy_bag(sim_bag, tmp_path / "cmd", edit))
    assert not report.passed
    j1, j2 = report.joints
    assert j1.max_abs_diff_nm <= 1e-9
    assert j2.worst_stamp_ns == target and abs(j2.max_abs_diff_nm - 1e-6) < 1e-9


def test_a_changed_input_changes_the_commands(sim_bag, tmp_path):
    """Open loop on the recorded inputs: a 1 µrad change of q at one cycle must show in the commands."""
    target = 100_000_000

    def edit(topic: str, t: int, data: bytes) -> bytes:
        if topic == "/mrm/joint_states" and t == target:
            js = MD.joint_state_from_cdr(data)
            return signal_cdr.joint_state_to_cdr(type(js)(js.stamp_ns, js.position + 1e-6, js.velocity, js.effort))
        return data

    report = regress_bag(_copy_bag(sim_bag, tmp_path / "js", edit))
    assert not report.passed
    assert min(j.worst_stamp_ns for j in report.joints) >= target  # nothing before the change differs


def test_missing_commands_are_counted_and_fail(sim_bag, tmp_path):
    report = regress_bag(_copy_bag(sim_bag, tmp_path / "nocmd", drop={"/mrm/joint_1/effort_command"}))
    assert not report.passed
    assert report.joints[0].compared == 0 and report.joints[0].missing_in_bag == 300


def test_bag_without_run_info_is_refused(sim_bag, tmp_path):
    with pytest.raises(BagError, match="run_info"):
        regress_bag(_copy_bag(sim_bag, tmp_path / "noinfo", drop={"/mrm/run_info"}))


def _critic_weights(players) -> dict[str, list[float]]:
    out = {}
    for p in players:
        w = list(p.critic.w) + list(getattr(p, "actor", []))
        out[f"joint_{p.joint_index}"] = [float(x) for x in w]
    return out


def test_initial_weights_come_from_run_info(tmp_path, monkeypatch):
    """A run started from other critic weights regresses only with the weights run_info carries."""
    import mrm_tools.run_info as ri

    monkeypatch.setattr(ri, "initial_weights", _critic_weights)

    def cold_start(components):
        for p in components[2]:
            p.critic.w = [0.6 * w for w in p.critic.w]

    bag = record_sim_bag(tmp_path / "cold", duration_s=0.2, prepare=cold_start)
    report = regress_bag(bag)
    assert report.used_initial_weights and report.passed, report.summary()
    # The same bag with run_info's initial weights removed: the fresh players start elsewhere.
    def strip(topic: str, t: int, data: bytes) -> bytes:
        if topic == "/mrm/run_info":
            import yaml

            info = yaml.safe_load(MD.decode(msg.STRING, data).data)
            info["initial_weights"] = {}
            return msg.encode_string(yaml.safe_dump(info))
        return data

    stripped = regress_bag(_copy_bag(bag, tmp_path / "stripped", strip))
    assert not stripped.used_initial_weights and not stripped.passed


def test_a_bag_from_before_the_cycle_order_key_regresses_in_its_own_order(tmp_path):
    """A bag recorded before contract v4 has no ``control.intention_lag_ticks`` in its run_info and ran with
    the players on q̂(k−1): every rebuild of the run (open loop here, the graph's through the same reader)
    must take that order, not today's default."""
    import yaml

    from mrm_tools.regression import read_recorded_run
    from mrm_tools.sim_recorder import record_lockstep_bag

    bag = record_lockstep_bag(tmp_path / "v3", "nominal", 0.2, overrides={"control.intention_lag_ticks": 1})

    def run_info_edit(set_lag):
        def edit(topic: str, t: int, data: bytes) -> bytes:
            if topic != "/mrm/run_info":
                return data
            info = yaml.safe_load(MD.decode(msg.STRING, data).data)
            info["scenario"]["control"].pop("intention_lag_ticks")
            if set_lag is not None:
                info["scenario"]["control"]["intention_lag_ticks"] = set_lag
            return msg.encode_string(yaml.safe_dump(info))
        return edit

    old = _copy_bag(bag, tmp_path / "old", run_info_edit(None))
    assert read_recorded_run(old).run_info["scenario"]["control"]["intention_lag_ticks"] == 1
    assert regress_bag(old).passed
    assert not regress_bag(_copy_bag(bag, tmp_path / "now", run_info_edit(0))).passed  # the order matters
