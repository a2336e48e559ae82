"""mrm_common.ros.cdr_layout.FixedLayout and the wire fast paths built on it, against the full decoder
and rclpy's own deserialisation."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from mrm_common.messages import encode_joint_trajectory
from mrm_common.signal_cdr import intention_to_cdr, player_state_to_cdr
from mrm_common.ros import wire
from mrm_common.ros.cdr_layout import FixedLayout
from mrm_common.signals import IntentionSample, PlayerState


def _state(rng, j):
    return PlayerState(rng.randrange(0, 2**31 * 10**9), j, *(rng.uniform(-1e3, 1e3) for _ in range(4)))


@pytest.mark.parametrize("j", [1, 2, 7, 12])
def test_player_state_fast_path_equals_the_decoder_and_rclpy(j):
    rng = random.Random(j)
    for _ in range(50):
        s = _state(rng, j)
        data = player_state_to_cdr(s)
        assert wire._player_state_layout(j).doubles(data) is not None  # the fast path is taken
        fast, slow = wire.player_state_in(data, j), wire._player_state_decoded(data, j)
        assert fast == slow == (s, "")
        ref = deserialize_message(data, JointTrajectory).points[0]
        assert (ref.positions[0], ref.velocities[0], ref.accelerations[0], ref.effort[0]) == (
            s.position, s.velocity, s.acceleration, s.u2)


@pytest.mark.parametrize("n", [1, 2, 3, 7])
def test_intention_fast_path_equals_the_decoder(n):
    rng = np.random.default_rng(n)
    x = rng.normal(size=(3, n))
    data = intention_to_cdr(IntentionSample(987654321, x[0], x[1], x[2], np.zeros(3)))
    fast, slow = wire.intention_in(data, n), wire._intention_decoded(data, n)
    assert fast[1] == slow[1] == "" and fast[0].stamp_ns == slow[0].stamp_ns == 987654321
    for a, b in ((fast[0].position, x[0]), (fast[0].velocity, x[1]), (fast[0].acceleration, x[2])):
        assert a.tolist() == b.tolist()


def test_every_structure_byte_is_checked():
    """Flipping any byte outside the stamp and the doubles makes the template not match."""
    lay = wire._player_state_layout(2)
    data = player_state_to_cdr(PlayerState(1, 2, 1.0, 2.0, 3.0, 4.0))
    doubles = set()
    for at, unpack in lay._runs:
        doubles |= set(range(at, at + unpack.size))
    for i in range(len(data)):
        flipped = bytearray(data)
        flipped[i] ^= 0x5A
        matched = lay.doubles(bytes(flipped)) is not None
        assert matched == (4 <= i < 12 or i in doubles), i
    assert lay.doubles(data + b"\0\0\0\0") is None and lay.doubles(data[:-1]) is None


def test_other_publishers_take_the_full_decoder_with_its_reason():
    framed = encode_joint_trajectory(5, ("joint_2",), (0.1,), (0.2,), (0.3,), (0.4,), frame_id="odd")
    assert wire._player_state_layout(2).doubles(framed) is None
    assert wire.player_state_in(framed, 2)[0] == PlayerState(5, 2, 0.1, 0.2, 0.3, 0.4)  # still valid
    assert wire.player_state_in(player_state_to_cdr(PlayerState(5, 3, 0, 0, 0, 0)), 2) == (None, "wrong_joint")
    nan = player_state_to_cdr(PlayerState(5, 2, math.nan, 0.0, 0.0, 0.0))
    assert wire.player_state_in(nan, 2) == (None, "not_finite")
    x = np.zeros(2)
    assert wire.intention_in(intention_to_cdr(IntentionSample(5, x, x, x, x)), 3) == (None, "wrong_length")


def test_a_template_needs_findable_doubles():
    with pytest.raises(ValueError):
        FixedLayout(lambda x: b"\0\1\0\0" + bytes(40), 1)
