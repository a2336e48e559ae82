"""Input hygiene: NaN/inf, wrong-length, wrong-joint and stale-stamped messages on every input
topic are dropped and counted, never acted on.

Two layers: the decoders (ROS-free, against rclpy's own serialisation) for each topic and
kind, and one running graph into which a probe injects every kind on every input topic.
"""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from graph_support import HERE, shared_probe
from mrm_common.ros import wire
from mrm_common.ros.convert import to_time

NAN, INF = math.nan, math.inf
STAMP = 1_234_567_890_123


def js(q=(0.1, 0.2), names=("joint_1", "joint_2"), v=None, e=None):
    return serialize_message(JointState(header=Header(stamp=to_time(STAMP)), name=list(names), position=list(q),
                                        velocity=list(v if v is not None else [0.5] * len(q)),
                                        effort=list(e if e is not None else [1.5] * len(q))))


def traj(names, q, effort=True):
    pt = JointTrajectoryPoint(positions=list(q), velocities=[0.2] * len(q), accelerations=[0.3] * len(q),
                              effort=[0.4] * len(q) if effort else [])
    return serialize_message(JointTrajectory(header=Header(stamp=to_time(STAMP)), joint_names=list(names), points=[pt]))


def wrench(f=(1.0, -2.0, 3.0), frame="base_link"):
    m = WrenchStamped()
    m.header.stamp, m.header.frame_id = to_time(STAMP), frame
    m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = f
    return serialize_message(m)


def cmd(effort=(0.7,), names=("joint_1",)):
    return serialize_message(JointState(header=Header(stamp=to_time(STAMP)), name=list(names), effort=list(effort)))


# ------------------------------------------------------------------ decoders (per topic)
def test_joint_states_decoder():
    s, why = wire.joint_state_in(js(), 2)
    assert why == "" and s.stamp_ns == STAMP and s.position.tolist() == [0.1, 0.2]
    assert s.velocity.tolist() == [0.5, 0.5] and s.effort.tolist() == [1.5, 1.5]
    assert wire.joint_state_in(js((NAN, 0.0)), 2) == (None, "not_finite")
    assert wire.joint_state_in(js(e=(0.0, -INF)), 2) == (None, "not_finite")
    assert wire.joint_state_in(js((0.1,), ("joint_1",)), 2) == (None, "wrong_length")
    assert wire.joint_state_in(js(v=(0.0,)), 2) == (None, "wrong_length")
    assert wire.joint_state_in(js(names=("joint_2", "joint_1")), 2) == (None, "wrong_joint")
    assert wire.joint_state_in(js()[:-5], 2) == (None, "malformed")


@pytest.mark.parametrize("frame", ["", "b", "base", "base_link", "a_frame_of_odd_len"])
@pytest.mark.parametrize("n", [1, 2, 3, 7, 12])
def test_joint_states_fast_path_matches_rclpy(frame, n):
    """Every header length (the doubles' alignment shifts with it) and robot size: rclpy's own decoding."""
    from rclpy.serialization import deserialize_message

    names = [f"joint_{i}" for i in range(1, n + 1)]
    msg = JointState(header=Header(stamp=to_time(STAMP), frame_id=frame), name=names,
                     position=[0.1 * i for i in range(n)], velocity=[-0.2 * i for i in range(n)],
                     effort=[1e3 * i for i in range(n)])
    data = serialize_message(msg)
    s, why = wire.joint_state_in(data, n)
    ref = deserialize_message(data, JointState)
    assert why == "" and s.stamp_ns == STAMP
    assert s.position.tolist() == list(ref.position) and s.velocity.tolist() == list(ref.velocity)
    assert s.effort.tolist() == list(ref.effort)
    swapped = serialize_message(JointState(header=msg.header, name=names[::-1], position=list(msg.position),
                                           velocity=list(msg.velocity), effort=list(msg.effort)))
    if n > 1:
        assert wire.joint_state_in(swapped, n) == (None, "wrong_joint")


def test_joint_states_decoded_once_per_message_object():
    """The readers of one composed process get the same sample for the same bytes object; it is read-only."""
    data = js()
    a, _ = wire.joint_state_in(data, 2)
    b, _ = wire.joint_state_in(data, 2)
    c, _ = wire.joint_state_in(bytes(bytearray(data)), 2)  # equal bytes, another object: decoded again
    assert a is b and c is not a and c.position.tolist() == a.position.tolist()
    with pytest.raises(ValueError):
        a.position[0] = 1.0
    assert wire.joint_state_in(data, 3) == (None, "wrong_length")  # another robot size: not the cached answer


def test_wrench_decoder():
    s, why = wire.wrench_in(wrench())
    assert why == "" and s.force.tolist() == [1.0, -2.0, 3.0] and s.stamp_ns == STAMP
    assert wire.wrench_in(wrench((NAN, 0, 0))) == (None, "not_finite")
    assert wire.wrench_in(wrench((0, INF, 0))) == (None, "not_finite")
    assert wire.wrench_in(wrench(frame="tool0")) == (None, "wrong_joint")
    assert wire.wrench_in(b"\x00\x01\x00\x00\x07") == (None, "malformed")


def test_intention_decoder():
    s, why = wire.intention_in(traj(("joint_1", "joint_2"), (0.1, 0.2)), 2)
    assert why == "" and s.position.tolist() == [0.1, 0.2] and s.acceleration.tolist() == [0.3, 0.3]
    assert wire.intention_in(traj(("joint_1", "joint_2"), (INF, 0.2)), 2) == (None, "not_finite")
    assert wire.intention_in(traj(("joint_1",), (0.1,)), 2) == (None, "wrong_length")
    assert wire.intention_in(traj(("joint_1", "joint_3"), (0.1, 0.2)), 2) == (None, "wrong_joint")
    two_points = JointTrajectory(joint_names=["joint_1", "joint_2"], points=[JointTrajectoryPoint()] * 2)
    assert wire.intention_in(serialize_message(two_points), 2) == (None, "malformed")


def test_player_state_decoder():
    s, why = wire.player_state_in(traj(("joint_2",), (0.1,)), 2)
    assert why == "" and (s.joint_index, s.position, s.velocity, s.acceleration, s.u2) == (2, 0.1, 0.2, 0.3, 0.4)
    assert wire.player_state_in(traj(("joint_2",), (NAN,)), 2) == (None, "not_finite")
    assert wire.player_state_in(traj(("joint_2",), (0.1,), effort=False), 2) == (None, "wrong_length")
    assert wire.player_state_in(traj(("joint_1",), (0.1,)), 2) == (None, "wrong_joint")


def test_effort_command_decoder():
    c, why = wire.effort_command_in(cmd(), 1)
    assert why == "" and (c.joint_index, c.effort, c.stamp_ns) == (1, 0.7, STAMP)
    assert wire.effort_command_in(cmd((NAN,)), 1) == (None, "not_finite")
    assert wire.effort_command_in(cmd((-INF,)), 1) == (None, "not_finite")
    assert wire.effort_command_in(cmd((0.1, 0.2)), 1) == (None, "wrong_length")
    assert wire.effort_command_in(cmd(names=("joint_2",)), 1) == (None, "wrong_joint")


# ------------------------------------------------------------------ the running graph
@pytest.fixture
def injected(request):
    return shared_probe(request, "hygiene", str(HERE / "data" / "graph200.yaml"), timeout=150)


KINDS = ("not_finite", "wrong_length", "wrong_joint", "stale")


def drops(r, node, topic):
    vals = r[node]["values"]
    key = f"dropped_{topic}_"
    # "late" = a genuine sample skipped by a player that fell behind (real time, loaded machine)
    return {k[len(key):]: int(v) for k, v in vals.items() if k.startswith(key) and not k.endswith("_late")}


def test_graph_joint_states_dropped_and_counted(injected):
    for node in ("joint_1_controller", "joint_2_controller", "intention_estimator"):
        d = drops(injected, node, "mrm.joint_states")
        assert d == {"not_finite": 2, "wrong_length": 1, "wrong_joint": 1, "stale": 1}, (node, d)
    # never acted on: no controller output for the injected (stale) stamp, none twice
    for key in ("cmd1", "cmd2", "intent"):
        o = injected["outputs"][key]
        assert o["n"] > 100 and o["unique"] == o["n"] and o["increasing"], (key, o)
    assert injected["injected_stamp_in_outputs"] == 0


def test_graph_wrench_dropped_and_counted(injected):
    d = drops(injected, "intention_estimator", "mrm.wrench")
    assert d == {"not_finite": 2, "malformed": 1, "wrong_joint": 1, "stale": 1}, d
    assert injected["outputs"]["intent"]["increasing"]


def test_graph_intention_dropped_and_counted(injected):
    for node in ("joint_1_controller", "joint_2_controller"):
        d = drops(injected, node, "mrm.intention")
        assert d == {"not_finite": 2, "wrong_length": 1, "wrong_joint": 1, "stale": 1}, (node, d)


def test_graph_player_state_dropped_and_counted(injected):
    d = drops(injected, "joint_2_controller", "mrm.joint_1.player_state")
    assert d == {"not_finite": 2, "wrong_length": 1, "wrong_joint": 1, "stale": 1}, d
    assert injected["outputs"]["cmd2"]["increasing"]


def test_graph_effort_command_dropped_and_counted(injected):
    d = drops(injected, "sim_bridge", "mrm.joint_1.effort_command")
    assert d["not_finite"] == 2 and d["wrong_length"] == 1 and d["wrong_joint"] == 1
    # the well-formed injected one comes from a node that is not joint_1's controller: refused before its
    # stamp is judged (command authority, docs/security.md)
    assert d["unauthorised"] >= 1
    applied = [float(x) for x in injected["sim_bridge"]["values"]["applied_effort"].split(",")]
    assert all(math.isfinite(x) for x in applied)
