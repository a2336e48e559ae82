"""mrm_tools.bag_completeness: the bag's counts against the publishers' own counters."""

from __future__ import annotations

import json

from mrm_common import messages as M
from mrm_common import topics as T
from mrm_common.bag import BagWriter, TopicSpec
from mrm_tools.bag_completeness import bag_counts, check_completeness


def _bag(path, n_js: int, n_diag: int):
    topics = [TopicSpec(T.JOINT_STATES.name, T.JOINT_STATES.msgtype), TopicSpec(T.DIAGNOSTICS.name, T.DIAGNOSTICS.msgtype),
              TopicSpec(T.WRENCH.name, T.WRENCH.msgtype)]
    with BagWriter(path, topics) as w:
        for k in range(n_js):
            w.write(T.JOINT_STATES.name, k, M.encode_clock(k))  # any bytes: only counted
        for k in range(n_diag):
            w.write(T.DIAGNOSTICS.name, k, M.encode_clock(k))
    return path


def _counts(folder, data: dict):
    folder.mkdir(exist_ok=True)
    for proc, nodes in data.items():
        (folder / f"{proc}.json").write_text(json.dumps(nodes))
    return folder


def test_complete_and_lost(tmp_path):
    bag = _bag(tmp_path / "bag", 100, 3)
    assert bag_counts(bag) == {T.JOINT_STATES.name: 100, T.DIAGNOSTICS.name: 3, T.WRENCH.name: 0}
    counts = _counts(tmp_path / "counts", {
        "control_graph": {"sim_bridge": {"published": {T.JOINT_STATES.name: 100, T.DIAGNOSTICS.name: 2,
                                                       "/parameter_events": 7}, "callback_s": 0.5},
                          "joint_1_controller": {"published": {T.DIAGNOSTICS.name: 2}, "callback_s": 0.25}}})
    c = check_completeness(bag, counts, [T.JOINT_STATES.name], ["control_graph"])
    assert c.complete and c.lost_cycle_messages == 0
    assert c.topics[T.DIAGNOSTICS.name] == {"published": 4, "recorded": 3, "lost": 1}  # reported, not a failure
    assert "/parameter_events" not in c.topics  # not recorded
    assert c.callback_s == {"sim_bridge": 0.5, "joint_1_controller": 0.25}
    assert "complete: 100 of 100" in c.summary()
    # the bridge says it published 103: three are missing from the bag → a loss
    counts2 = _counts(tmp_path / "c2", {"control_graph": {"sim_bridge": {"published": {T.JOINT_STATES.name: 103,
                                                                                       T.WRENCH.name: 5}}}})
    c2 = check_completeness(bag, counts2, [T.JOINT_STATES.name, T.WRENCH.name], ["control_graph"])
    assert not c2.complete and c2.lost_cycle_messages == 8
    assert c2.topics[T.WRENCH.name]["lost"] == 5
    assert "INCOMPLETE: 8 of 108" in c2.summary()


def test_a_process_without_counts_is_not_complete(tmp_path):
    bag = _bag(tmp_path / "bag", 10, 0)
    counts = _counts(tmp_path / "counts", {"recorder": {"recorder": {"published": {}}}})
    c = check_completeness(bag, counts, [T.JOINT_STATES.name], ["recorder", "control_graph"])
    assert c.missing_counts == ["control_graph"] and not c.complete
    assert "no counts from control_graph" in c.summary()
