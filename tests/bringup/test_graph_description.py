"""mrm_bringup.graph_description: the one description of the graph (ROS-free)."""

from __future__ import annotations

import importlib

import pytest

from mrm_bringup.graph_description import COMPOSED_PROCESS, describe_graph
from mrm_common import topics as T


@pytest.mark.parametrize("bridge", ["sim", "can"])
@pytest.mark.parametrize("n", [1, 2, 3])
def test_nodes_names_and_params(bridge, n):
    d = describe_graph(n, bridge=bridge)
    names = d.names
    assert names[0] == "recorder"  # started first: it must miss nothing
    assert [f"joint_{i}_controller" for i in range(1, n + 1)] == [x for x in names if x.startswith("joint_")]
    assert d.bridge_node.name == f"{bridge}_bridge"
    assert ("module_emulator" in names) == (bridge == "can")
    assert d.params_sections()["joint_2_controller" if n >= 2 else "joint_1_controller"]["ros__parameters"] == \
        {"joint_index": 2 if n >= 2 else 1}
    assert len(set(names)) == len(names)


def test_factories_and_modules_exist():
    """Every node's factory class and module are real (the composed process imports them)."""
    for bridge in ("sim", "can"):
        for nd in describe_graph(2, bridge=bridge).nodes:
            mod, cls = nd.factory.split(":")
            assert mod == nd.module
            assert hasattr(importlib.import_module(mod), cls), nd.factory
            assert hasattr(importlib.import_module(nd.module), "main")


def test_one_process_per_node_unless_composed():
    d = describe_graph(3)
    assert list(d.processes()) == d.names
    c = describe_graph(3, composed=True, lockstep=True)
    procs = c.processes()
    assert list(procs) == ["recorder", COMPOSED_PROCESS]
    assert [nd.name for nd in procs[COMPOSED_PROCESS]] == ["sim_bridge", "joint_1_controller", "joint_2_controller",
                                                           "joint_3_controller", "intention_estimator"]
    assert c.process_of("joint_2_controller") == COMPOSED_PROCESS and c.process_of("recorder") == "recorder"
    # real time: the emulated plant is composed as well (no DDS hop on the cycle's path)
    rt = describe_graph(3, composed=True).processes()
    assert list(rt) == ["recorder", COMPOSED_PROCESS]
    assert [nd.name for nd in rt[COMPOSED_PROCESS]] == ["sim_bridge", "joint_1_controller", "joint_2_controller",
                                                        "joint_3_controller", "intention_estimator"]
    # the emulator stands in for the hardware: its own process also when composed; can_bridge is composed
    for lockstep in (False, True):
        can = describe_graph(2, bridge="can", composed=True, lockstep=lockstep).processes()
        assert list(can) == ["recorder", "module_emulator", COMPOSED_PROCESS]
        assert [nd.name for nd in can[COMPOSED_PROCESS]] == ["can_bridge", "joint_1_controller", "joint_2_controller",
                                                             "intention_estimator"]


def test_dds_subscribers_per_process_and_composed():
    n = 3
    d = describe_graph(n)
    s = d.dds_subscribers()
    assert s[T.JOINT_STATES.name] == n + 2  # players, estimator, recorder
    assert s[T.EFFORT_COMMAND.for_joint(2).name] == 2  # bridge, recorder
    assert s[T.PLAYER_STATE.for_joint(2).name] == 3  # joints 1 and 3, recorder
    assert s[T.PLAYER_STATE.for_joint(1).name] == 2
    c = describe_graph(n, composed=True, lockstep=True)
    sc = c.dds_subscribers()
    # in the composed process the cycle's data is handed over in-process: only the recorder is on DDS
    for t in (T.JOINT_STATES, T.WRENCH, T.INTENTION, T.EFFORT_COMMAND.for_joint(1), T.PLAYER_STATE.for_joint(2)):
        assert sc[t.name] == 1, t.name
    assert sc[T.ENABLE.name] == 2  # enable comes from outside: bridge + recorder on DDS
    assert T.EFFORT_COMMAND.for_joint(3).name in c.intra_process_topics()
    assert T.ENABLE.name not in c.intra_process_topics()
    assert not describe_graph(n, record=False, composed=True, lockstep=True).dds_subscribers().get(T.JOINT_STATES.name)
    # real time, composed: the sim bridge is in the process too, so only the recorder reads the cycle on DDS
    rt = describe_graph(n, composed=True).dds_subscribers()
    assert rt[T.JOINT_STATES.name] == 1 and rt[T.EFFORT_COMMAND.for_joint(1).name] == 1
    assert rt[T.PLAYER_STATE.for_joint(2).name] == 1
    # one process per node: every reader has its own DDS subscription
    assert describe_graph(n, bridge="can").dds_subscribers()[T.JOINT_STATES.name] == n + 2


@pytest.mark.parametrize("composed", [False, True])
def test_record_channel_takes_the_recorder_off_dds(composed):
    """With the recording channel the recorder subscribes no cycle topic on DDS; the rest stays."""
    n = 2
    plain = describe_graph(n, composed=composed)
    ch = describe_graph(n, composed=composed, record_channel=True)
    assert not plain.channel_topics
    assert set(ch.channel_topics) == set(ch.cycle_topics()) and T.JOINT_STATES.name in ch.channel_topics
    a, b = plain.dds_subscribers(), ch.dds_subscribers()
    for t in ch.channel_topics:
        assert b.get(t, 0) == a.get(t, 0) - 1, t  # exactly the recorder's subscription is gone
    for t in (T.DIAGNOSTICS.name, T.ENABLE.name, T.ROBOT_DESCRIPTION.name):
        assert b.get(t) == a.get(t), t
    assert not describe_graph(n, record=False, record_channel=True).channel_topics  # no recorder, no channel


def test_neighbours_follow_the_controller():
    d = describe_graph(3, neighbours={1: (), 2: (), 3: ()})  # a controller without coupling (pd)
    assert T.PLAYER_STATE.for_joint(2).name not in d.node("joint_1_controller").subscribes
    assert d.dds_subscribers()[T.PLAYER_STATE.for_joint(2).name] == 1  # the recorder only


def test_recorded_and_cycle_topics():
    d = describe_graph(2, lockstep=True)
    rec = {t.name for t in d.recorded_topics}
    assert rec == {t.name for t in T.contract_topics(2, lockstep=True)}
    assert set(d.node("recorder").subscribes) == rec
    cyc = set(d.cycle_topics())
    assert {T.JOINT_STATES.name, T.CLOCK.name, T.CRITIC.for_joint(2).name, T.HUMAN_FORCE_TRUE.name} <= cyc
    assert T.DIAGNOSTICS.name not in cyc and T.ENABLE.name not in cyc
    assert T.CLOCK.name not in describe_graph(2).cycle_topics()
    # every recorded topic with a publisher in the graph, except run_info/enable/estop (the launcher's)
    pubs = d.publishers()
    assert all(t in pubs for t in cyc)
    assert {T.RUN_INFO.name, T.ENABLE.name, T.ESTOP.name}.isdisjoint(pubs)


def test_only_keeps_a_subgraph():
    d = describe_graph(2, lockstep=True, record=False).only(("estimator", "controller"))
    assert d.names == ["joint_1_controller", "joint_2_controller", "intention_estimator"]


@pytest.mark.parametrize("kw", [{"bridge": "serial"}, {"n_joints": 0}])
def test_bad_input(kw):
    args = {"n_joints": 2, **kw}
    with pytest.raises(ValueError):
        describe_graph(args.pop("n_joints"), **args)
