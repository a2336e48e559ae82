"""Columnar decoding and the chunk reader, against rosbags' per-message decoder and the mcap library."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from mcap.records import Chunk
from mcap.stream_reader import StreamReader, breakup_chunk

from mrm_common import messages as M

from mrm_common import signal_cdr
from mrm_common.bag import BagWriter, TopicSpec, read_bag, read_series
from mrm_common.bag.columns import decode_columns
from mrm_common.bag.reader import ChunkMessage, chunk_records, iter_raw, mcap_files
from mrm_common.bag.series import _Collector
from mrm_common.signals import CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState

SPECS = [TopicSpec("/mrm/joint_states", M.JOINT_STATE), TopicSpec("/mrm/wrench", M.WRENCH_STAMPED),
         TopicSpec("/mrm/joint_1/effort_command", M.JOINT_STATE), TopicSpec("/mrm/intention", M.JOINT_TRAJECTORY),
         TopicSpec("/mrm/joint_1/player_state", M.JOINT_TRAJECTORY),
         TopicSpec("/mrm/joint_1/critic", M.FLOAT64_MULTI_ARRAY), TopicSpec("/mrm/intention_cartesian", M.POINT_STAMPED),
         TopicSpec("/mrm/estop", M.BOOL), TopicSpec("/mrm/run_info", M.STRING, "transient_local"),
         TopicSpec("/clock", M.CLOCK)]


def _write(path, n: int, odd_at: int | None = None, seed: int = 3) -> None:
    """A bag of every columnar type; ``odd_at``: that cycle's joint_states has 3 joints, the intention
    2 points' worth of names, the critic another layout (a topic that does not share one layout)."""
    rng = np.random.default_rng(seed)
    t0 = 7_000_000_000
    with BagWriter(path, SPECS) as bag:
        bag.write("/mrm/run_info", t0, M.encode_string("seed: 3"))
        for k in range(n):
            t = t0 + k * 1_000_000 - (2_000_000_000 if k == 2 else 0)  # one stamp with a negative second offset
            odd = k == odd_at
            nj = 3 if odd else 2
            q, v, e = rng.normal(size=nj), rng.normal(size=nj), rng.normal(size=nj)
            bag.write("/clock", t, M.encode_clock(t))
            bag.write("/mrm/joint_states", t + 3, signal_cdr.joint_state_to_cdr(JointStateSample(t, q, v, e)))
            bag.write("/mrm/wrench", t + 4, M.encode_wrench_stamped(t, rng.normal(size=3), rng.normal(size=3)))
            # the credential changes every message: columns must not take it for structure
            bag.write("/mrm/joint_1/effort_command", t + 5,
                      signal_cdr.effort_command_to_cdr(EffortCommand(t, 1, float(e[0])), f"{k:032x}"))
            bag.write("/mrm/intention", t + 5, signal_cdr.intention_to_cdr(
                IntentionSample(t, q, v, e, np.zeros(3)), names=("a", "b", "c")[:nj] if odd else None))
            bag.write("/mrm/joint_1/player_state", t + 6,
                      signal_cdr.player_state_to_cdr(PlayerState(t, 1, *rng.normal(size=4))))
            labels = (("own", 3), ("neighbours", 3)) if odd else (("own", 3), ("neighbours", 2))
            bag.write("/mrm/joint_1/critic", t + 6,
                      signal_cdr.critic_to_cdr(CriticState(t, 1, rng.normal(size=6 if odd else 5), float(k), -1.0, labels)))
            bag.write("/mrm/intention_cartesian", t + 6, M.encode_point_stamped(t, rng.normal(size=3)))
            bag.write("/mrm/estop", t + 7, M.encode_bool(k % 3 == 0))


def _per_message(path) -> dict:
    """The oracle: every message decoded by rosbags and collected one by one."""
    collectors: dict[str, _Collector] = {}
    for msg in read_bag(path):
        c = collectors.get(msg.topic) or collectors.setdefault(msg.topic, _Collector(msg.topic, msg.msgtype))
        c.add(msg.log_time_ns, msg.message)
    return {k: c.result() for k, c in collectors.items()}


def _assert_same(got: dict, want: dict) -> None:
    assert list(got) == list(want)
    for topic, w in want.items():
        g = got[topic]
        assert (g.msgtype, g.names) == (w.msgtype, w.names), topic
        assert np.array_equal(g.log_time_ns, w.log_time_ns) and np.array_equal(g.stamp_ns, w.stamp_ns), topic
        assert g.stamp_ns.dtype == w.stamp_ns.dtype, topic
        assert set(g.fields) == set(w.fields), topic
        for name, arr in w.fields.items():
            assert g.fields[name].dtype == arr.dtype and g.fields[name].shape == arr.shape, (topic, name)
            assert np.array_equal(g.fields[name], arr, equal_nan=True), (topic, name)
        assert g.values == w.values, topic


@pytest.mark.parametrize("odd_at", [None, 5])
def test_read_series_equals_rosbags_per_message(tmp_path, odd_at):
    path = tmp_path / "bag"
    _write(path, 12, odd_at)
    _assert_same(read_series(path), _per_message(path))


def test_columns_are_used_for_one_layout_and_refused_otherwise(tmp_path):
    path = tmp_path / "bag"
    _write(path, 8, odd_at=4)
    raw: dict[str, list[bytes]] = {}
    types: dict[str, str] = {}
    for r in iter_raw(path):
        raw.setdefault(r.topic, []).append(r.data)
        types[r.topic] = r.msgtype
    # one layout (the credential differs in every message): columns
    cmd = decode_columns(types["/mrm/joint_1/effort_command"], raw["/mrm/joint_1/effort_command"])
    assert cmd is not None and cmd.fields["effort"].shape == (8, 1)
    assert decode_columns(types["/mrm/wrench"], raw["/mrm/wrench"]) is not None
    # another length, other names, another critic layout: per message
    for topic in ("/mrm/joint_states", "/mrm/intention", "/mrm/joint_1/critic"):
        assert decode_columns(types[topic], raw[topic]) is None, topic
        assert decode_columns(types[topic], raw[topic][:4]) is not None, topic  # before the odd one: one layout
    # same length, one name character changed: the structure check refuses it
    js = list(raw["/mrm/joint_1/effort_command"])
    js[3] = js[3].replace(b"joint_1", b"joint_9")
    assert len(js[3]) == len(js[0]) and decode_columns(M.JOINT_STATE, js) is None
    assert decode_columns(M.STRING, raw["/mrm/run_info"]) is None  # not a columnar type
    assert decode_columns(M.JOINT_STATE, [b"\x00\x01\x00\x00\x05"]) is None  # does not walk
    assert decode_columns(M.JOINT_STATE, [b"\x01\x00\x00\x00"]) is None  # big-endian CDR
    assert decode_columns(M.JOINT_STATE, []) is None


def test_chunk_records_match_the_library(tmp_path):
    path = tmp_path / "bag"
    _write(path, 20)
    chunks = []
    with open(mcap_files(path)[0], "rb") as fh:
        chunks = [r for r in StreamReader(fh, emit_chunks=True).records if isinstance(r, Chunk)]
    assert chunks
    for chunk in chunks:
        ours, theirs = chunk_records(chunk), breakup_chunk(chunk, validate_crc=True)
        assert len(ours) == len(theirs)
        for a, b in zip(ours, theirs):
            if isinstance(a, ChunkMessage):
                assert (a.channel_id, a.sequence, a.log_time, a.publish_time, a.data) == \
                    (b.channel_id, b.sequence, b.log_time, b.publish_time, b.data)
            else:
                assert a == b
    chunk = chunks[0]
    cut = dataclasses.replace(chunk, uncompressed_size=chunk.uncompressed_size - 5, uncompressed_crc=0,
                              data=chunk.data[:-5])
    with pytest.raises(ValueError, match="past the chunk|truncated"):
        chunk_records(cut)
