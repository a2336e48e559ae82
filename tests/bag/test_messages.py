"""mrm_common.messages against two independent implementations: rosbags and rclpy's type support.

rclpy.serialization needs no rclpy context and creates no DDS participant (checked below), so
these tests run outside a network namespace.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from bag_cases import contract_cases, joint_state, multi_array, same_values, trajectory
from hypothesis import given, settings
from hypothesis import strategies as st

from mrm_common import messages as M

from mrm_common import signal_cdr

from mrm_common import message_decoding as MD
from mrm_common.errors import ProtocolError
from mrm_common.signals import CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

rclpy_serialization = pytest.importorskip("rclpy.serialization")
CASES = contract_cases()
IDS = [f"{c[0].split('/')[-1]}-{i}" for i, c in enumerate(CASES)]


def _store():
    return MD.typestore()


def _socket_count() -> int:
    count = 0
    for fd in os.listdir("/proc/self/fd"):
        try:
            count += os.readlink(f"/proc/self/fd/{fd}").startswith("socket:")
        except OSError:
            pass
    return count


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_bytes_equal_rosbags(case):
    msgtype, mine, ros, _ = case
    assert mine == bytes(_store().serialize_cdr(ros, msgtype))


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_rclpy_decodes_ours_tosame_values(case):
    msgtype, mine, _, cl = case
    decoded = rclpy_serialization.deserialize_message(mine, type(cl))
    same_values(decoded, cl)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_rclpy_bytes_decode_with_rosbags_and_ours(case):
    msgtype, mine, ros, cl = case
    theirs = rclpy_serialization.serialize_message(cl)
    # padding (and, after empty sequences, a few trailing bytes) differ: rclpy leaves them uninitialised
    # and rosbags' deserialize_cdr refuses more than 3 trailing bytes, so its decoder is called directly
    assert len(theirs) >= len(mine)
    store = _store()
    msgdef = store.get_msgdef(msgtype)
    decoded, end = msgdef.deserialize_cdr_le(memoryview(theirs)[4:], 0, msgdef.cls, store)
    assert end + 4 == len(mine)
    same_values(decoded, ros)
    same_values(MD.decode(msgtype, theirs), ros)


def test_rclpy_serialization_creates_no_participant():
    from std_msgs.msg import String

    before = _socket_count()
    for _ in range(3):
        rclpy_serialization.deserialize_message(rclpy_serialization.serialize_message(String(data="x")), String)
    import rclpy

    assert not rclpy.ok()  # no context was initialised
    assert _socket_count() == before


names = st.lists(st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)), max_size=9),
                 max_size=4)
floats = st.lists(st.floats(allow_nan=False, width=64), max_size=5)
stamps = st.integers(min_value=0, max_value=2**31 * 10**9 - 1)


@settings(max_examples=60, deadline=None)
@given(stamps, st.text(max_size=7).filter(lambda s: "\x00" not in s), names, floats, floats, floats)
def test_joint_state_random(ns, frame, joint_names, pos, vel, eff):
    msgtype, mine, ros, cl = joint_state(ns, frame, joint_names, pos, vel, eff)
    assert mine == bytes(_store().serialize_cdr(ros, msgtype))
    same_values(rclpy_serialization.deserialize_message(mine, type(cl)), cl)


@settings(max_examples=40, deadline=None)
@given(stamps, names, floats, floats, floats, floats, st.integers(0, 2**31 * 10**9 - 1))
def test_trajectory_random(ns, joint_names, pos, vel, acc, eff, tfs):
    msgtype, mine, ros, _ = trajectory(ns, "f", joint_names, pos, vel, acc, eff, tfs)
    assert mine == bytes(_store().serialize_cdr(ros, msgtype))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.text(max_size=6).filter(lambda s: "\x00" not in s), st.integers(0, 2**32 - 1),
                          st.integers(0, 2**32 - 1)), max_size=4), floats, st.integers(0, 2**32 - 1))
def test_multi_array_random(dims, data, offset):
    msgtype, mine, ros, _ = multi_array(dims, data, offset)
    assert mine == bytes(_store().serialize_cdr(ros, msgtype))


def test_numpy_and_tuple_inputs_encode_identically():
    a = M.encode_joint_state(7, ("joint_1", "joint_2"), np.array([1.0, 2.0]), [3, 4], (5.0, 6.0))
    b = M.encode_joint_state(7, ["joint_1", "joint_2"], (1.0, 2.0), np.array([3.0, 4.0], np.float32), [5.0, 6.0])
    assert a == b


def test_signal_round_trips():
    js = JointStateSample(123_000_000_456, np.array([0.1, 0.2]), np.array([-1.0, 2.0]), np.array([3.0, 4.0]))
    back = MD.joint_state_from_cdr(signal_cdr.joint_state_to_cdr(js))
    assert back.stamp_ns == js.stamp_ns and np.array_equal(back.position, js.position)
    assert np.array_equal(back.velocity, js.velocity) and np.array_equal(back.effort, js.effort)
    assert _store().deserialize_cdr(signal_cdr.joint_state_to_cdr(js), M.JOINT_STATE).name == ["joint_1", "joint_2"]

    w = MD.wrench_from_cdr(signal_cdr.wrench_to_cdr(WrenchSample(9, np.array([1.0, 2.0, -3.0]))))
    assert w.stamp_ns == 9 and np.array_equal(w.force, [1.0, 2.0, -3.0])

    intent = IntentionSample(11, np.array([1.0, 2.0]), np.array([3.0, 4.0]), np.array([5.0, 6.0]),
                             np.array([0.3, 0.0, 0.1]))
    back_i = MD.intention_from_cdr(signal_cdr.intention_to_cdr(intent), signal_cdr.intention_cartesian_to_cdr(intent))
    for field in ("position", "velocity", "acceleration", "cartesian"):
        assert np.array_equal(getattr(back_i, field), getattr(intent, field))

    ps = PlayerState(13, 2, 0.5, -0.25, 4.0, 0.75)
    assert MD.player_state_from_cdr(signal_cdr.player_state_to_cdr(ps)) == ps
    ec = EffortCommand(15, 3, -2.5)
    assert MD.effort_command_from_cdr(signal_cdr.effort_command_to_cdr(ec)) == ec

    critic = CriticState(17, 1, np.arange(5.0), 2.5, -0.5, (("own", 3), ("neighbours", 2)))
    back_c = MD.critic_from_cdr(signal_cdr.critic_to_cdr(critic), joint_index=1, stamp=17)
    assert np.array_equal(back_c.weights, critic.weights) and back_c.labels == critic.labels
    assert (back_c.cost, back_c.residual) == (2.5, -0.5)
    unlabelled = CriticState(0, 2, np.ones(3), 1.0, 0.0)
    assert MD.critic_from_cdr(signal_cdr.critic_to_cdr(unlabelled), 2).labels == ()


def test_critic_layout_labels_blocks():
    critic = CriticState(0, 1, np.zeros(4), 0.0, 0.0, (("own", 3), ("neighbours", 1)))
    msg = MD.decode(M.FLOAT64_MULTI_ARRAY, signal_cdr.critic_to_cdr(critic))
    assert [(d.label, d.size) for d in msg.layout.dim] == [("own", 3), ("neighbours", 1), ("cost", 1),
                                                          ("residual", 1)]
    assert len(msg.data) == 6


def test_bad_inputs_raise_protocol_error():
    with pytest.raises(ProtocolError, match="labels"):
        signal_cdr.critic_to_cdr(CriticState(0, 1, np.zeros(4), 0.0, 0.0, (("own", 3),)))
    with pytest.raises(ProtocolError, match="force"):
        M.encode_wrench_stamped(0, (1.0, 2.0))
    with pytest.raises(ProtocolError, match="NUL"):
        M.encode_string("a\x00b")
    with pytest.raises(ProtocolError, match="joint_<i>"):
        MD.effort_command_from_cdr(M.encode_joint_state(0, ("elbow",), (), (), (1.0,)))
    with pytest.raises(ProtocolError, match="cannot decode"):
        MD.decode(M.JOINT_STATE, b"\x00\x01\x00\x00\x01")
    with pytest.raises(ProtocolError, match="one point"):
        ros = trajectory(0, "", ("joint_1",), (), (), (), (), 0)[2]
        ros.points = []
        MD.intention_from_cdr(bytes(_store().serialize_cdr(ros, M.JOINT_TRAJECTORY)))


def test_stamps_split_like_ros_time():
    msg = MD.decode(M.CLOCK, M.encode_clock(3 * 10**9 + 7))
    assert (msg.clock.sec, msg.clock.nanosec) == (3, 7)


def test_uncached_frame_id_gives_the_cached_encoders_bytes():
    """A credential (a frame_id that changes every message) is encoded outside the caches, to the same bytes."""
    from mrm_common.bag import cdr
    from mrm_common.bag.msgdefs import typestore

    before = len(cdr._PREFIX_CACHE)
    for k, cred in enumerate(("", "0" * 32, "ab" * 16, "x", "übung")):
        cmd = EffortCommand(1_000_000 * k + 7, 2, 0.25 * k)
        fast = signal_cdr.effort_command_to_cdr(cmd, cred)
        cached = M.encode_joint_state(cmd.stamp_ns, ("joint_2",), (), (), (cmd.effort,), cred)
        assert fast == cached
        msg = typestore().deserialize_cdr(fast, M.JOINT_STATE)
        assert msg.header.frame_id == cred and list(msg.name) == ["joint_2"] and list(msg.effort) == [cmd.effort]
    assert len(cdr._PREFIX_CACHE) <= before + 5  # the cached calls above only
    with pytest.raises(ProtocolError):
        signal_cdr.effort_command_to_cdr(EffortCommand(0, 1, 0.0), "a\x00b")
