"""mrm_common.ros.in_process_message and the readers of mrm_common.ros.wire for it: a message handed over
in the process is read from its sample exactly as its bytes would be decoded (oracle: the decoder on the
same bytes), with the same hygiene, and the publisher's later changes do not reach the reader."""

from __future__ import annotations

import math

import numpy as np
import pytest


from mrm_common import signal_cdr
from mrm_common.command_authority import IN_PROCESS, UNAUTHORISED, CommandAuthority, CommandSigner
from mrm_common.ros import intra_process as ip
from mrm_common.ros import wire
from mrm_common.ros.in_process_message import InProcessMessage, in_process_message
from mrm_common.signals import EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

RNG = np.random.default_rng(7)
STAMP = 1_234_567_890_123


def _joint_state(n=2, bad=None):
    s = JointStateSample(STAMP, RNG.normal(size=n), RNG.normal(size=n), RNG.normal(size=n))
    if bad is not None:
        s.velocity[0] = bad
    return s


def _intention(n=2):
    return IntentionSample(STAMP, RNG.normal(size=n), RNG.normal(size=n), RNG.normal(size=n), RNG.normal(size=3))


# (encoder, reader, sample maker) per per-cycle message of the graph
CASES = {
    "joint_states": (lambda s: signal_cdr.joint_state_to_cdr(s), lambda d: wire.joint_state_in(d, 2), _joint_state),
    "wrench": (signal_cdr.wrench_to_cdr, wire.wrench_in, lambda: WrenchSample(STAMP, RNG.normal(size=3), True)),
    "intention": (lambda s: signal_cdr.intention_to_cdr(s), lambda d: wire.intention_in(d, 2), _intention),
    "player_state": (signal_cdr.player_state_to_cdr, lambda d: wire.player_state_in(d, 2),
                     lambda: PlayerState(STAMP, 2, *map(float, RNG.normal(size=4)))),
    "effort_command": (lambda s: signal_cdr.effort_command_to_cdr(s, "cred"), lambda d: wire.effort_command_in(d, 1),
                       lambda: EffortCommand(STAMP, 1, float(RNG.normal()))),
}


def _fields(sample):
    out = {}
    for f in sample.__slots__:
        v = getattr(sample, f)
        out[f] = (v.dtype, v.shape, v.tobytes()) if isinstance(v, np.ndarray) else (type(v), v)
    return out


@pytest.mark.parametrize("kind", sorted(CASES))
def test_handed_sample_reads_as_its_bytes_decode(kind):
    encode, read, make = CASES[kind]
    for _ in range(5):
        sample = make()
        data = encode(sample)
        decoded, why = read(bytes(data))
        handed, why_h = read(in_process_message(data, sample))
        assert why == why_h == "" and decoded is not None and handed is not None
        # every field bit for bit, of the same type (e.g. the wrench's `estimated` and the intention's
        # `cartesian` are not on the wire: the handed reading leaves them out too)
        nan_safe = {k: v for k, v in _fields(decoded).items()}
        assert _fields(handed) == nan_safe


def test_the_handed_sample_is_read_not_the_bytes():
    """Bytes that do not decode, handed with a good sample: the reader takes the sample (no decode ran)."""
    s = _joint_state()
    got, why = wire.joint_state_in(in_process_message(b"\x00\x01\x00\x00garbage", s), 2)
    assert why == "" and np.array_equal(got.position, s.position)
    assert wire.joint_state_in(b"\x00\x01\x00\x00garbage", 2) == (None, wire.MALFORMED)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_handed_values_are_refused_like_their_bytes(bad):
    s = _joint_state(bad=bad)
    data = signal_cdr.joint_state_to_cdr(s)
    assert wire.joint_state_in(in_process_message(data, s), 2) == (None, wire.NOT_FINITE)
    assert wire.joint_state_in(bytes(data), 2) == (None, wire.NOT_FINITE)
    c = EffortCommand(STAMP, 1, bad)
    assert wire.effort_command_in(in_process_message(signal_cdr.effort_command_to_cdr(c), c), 1) == (None, wire.NOT_FINITE)
    p = PlayerState(STAMP, 2, 0.0, bad, 0.0, 0.0)
    assert wire.player_state_in(in_process_message(signal_cdr.player_state_to_cdr(p), p), 2) == (None, wire.NOT_FINITE)


def test_wrong_length_joint_or_form_falls_back_to_the_bytes_and_their_reason():
    s = _joint_state(n=3)
    assert wire.joint_state_in(in_process_message(signal_cdr.joint_state_to_cdr(s), s), 2) == (None, wire.WRONG_LENGTH)
    c = EffortCommand(STAMP, 2, 0.5)
    assert wire.effort_command_in(in_process_message(signal_cdr.effort_command_to_cdr(c), c), 1) == (None, wire.WRONG_JOINT)
    # a sample of another form (float32 arrays) is not trusted: the bytes are decoded
    s2 = _joint_state()
    data = signal_cdr.joint_state_to_cdr(s2)
    odd = JointStateSample(STAMP, s2.position.astype(np.float32), s2.velocity, s2.effort)
    got, _ = wire.joint_state_in(in_process_message(data, odd), 2)
    assert got.position.dtype == np.float64 and np.array_equal(got.position, s2.position)
    assert not got.position.flags.writeable  # decoded once for every reader of the message: shared, read-only


def test_a_published_sample_cannot_change_under_its_readers():
    s = _intention()
    handed = in_process_message(signal_cdr.intention_to_cdr(s), s)
    with pytest.raises(ValueError):
        s.position[0] = 99.0  # the publisher reusing its arrays after publishing
    got, _ = wire.intention_in(handed, 2)
    with pytest.raises(ValueError):
        got.velocity[0] = 1.0  # a reader changing what the next one reads
    assert np.isnan(got.cartesian).all() and not got.cartesian.flags.writeable


def test_a_handed_command_is_in_process_and_taken_without_its_credential():
    key = bytes(range(32))
    auth = CommandAuthority(2, key)
    c = EffortCommand(STAMP, 1, 0.25)
    forged = signal_cdr.effort_command_to_cdr(c, "0" * 32)
    assert wire.command_credential(in_process_message(forged, c)) is IN_PROCESS
    assert auth.check(c, wire.command_credential(in_process_message(forged, c))) is None
    # the same bytes over DDS (plain bytes) are judged by their credential
    assert auth.check(c, wire.command_credential(forged)) == UNAUTHORISED
    good = signal_cdr.effort_command_to_cdr(c, CommandSigner(key).credential(c))
    assert auth.check(c, wire.command_credential(good)) is None


class _Pub:
    def __init__(self, topic):
        self.topic_name, self.sent = topic, []

    def publish(self, m):
        self.sent.append(m)

    def get_subscription_count(self):
        return 1


class _Tap:
    def __init__(self):
        self.added = []

    def add(self, m):
        self.added.append(m)


class _Node:
    def resolve_topic_name(self, t):
        return t

    def create_timer(self, period, cb):
        class T:
            def cancel(self): ...

            def is_canceled(self):
                return True

            def reset(self): ...
        return T()


def test_publisher_hands_the_sample_in_process_and_plain_bytes_to_dds_and_the_recorder():
    m = ip.IntraProcess(1.0)
    tap = _Tap()
    pub = m.add_publisher(_Pub("/mrm/joint_states"), None, tap)
    got = []
    m.add_subscription(_Node(), None, "/mrm/joint_states", got.append, None, True, {})
    m.finalize(_Node())
    s = _joint_state()
    data = signal_cdr.joint_state_to_cdr(s)
    m.enter()
    pub.publish(data, s)
    m.exit()
    assert len(got) == 1 and type(got[0]) is InProcessMessage and got[0] == data
    assert got[0].sample is s and not s.position.flags.writeable
    assert [type(x) for x in pub.pub.sent] == [bytes] and [type(x) for x in tap.added] == [bytes]
    m.enter()
    pub.publish(data)  # no sample: the bytes as they are
    m.exit()
    assert type(got[1]) is bytes
