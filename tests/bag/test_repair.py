"""repair(): a bag cut at any byte is rewritten from its complete chunks into a bag rosbags opens."""

from __future__ import annotations

import os

import pytest
from mcap.reader import make_reader

from mrm_common.bag import BagWriter, TopicSpec, read_bag
from mrm_common.bag.metadata import read_metadata_file
from mrm_common.bag.repair import repair
from mrm_common.errors import BagError
from mrm_common.messages import BOOL, JOINT_STATE, STRING, encode_bool, encode_joint_state, encode_string

rosbags_highlevel = pytest.importorskip("rosbags.highlevel")


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _make_bag(path, n=3000):
    topics = [TopicSpec("/mrm/joint_states", JOINT_STATE), TopicSpec("/mrm/estop", BOOL, "transient_local"),
              TopicSpec("/mrm/run_info", STRING, "transient_local"), TopicSpec("/mrm/unused", BOOL)]
    with BagWriter(path, topics, chunk_size=8192, run_info="seed: 7\n") as writer:
        writer.write("/mrm/run_info", 1, encode_string("seed: 7\n"))
        for k in range(n):
            writer.write("/mrm/joint_states", 10 + k, encode_joint_state(k, ("joint_1",), (k,), (), ()))
            if k % 100 == 0:
                writer.write("/mrm/estop", 10 + k, encode_bool(False))
    return writer.mcap_path


def _chunk_ends(mcap_path):
    """(end offset of each chunk record, messages up to and including it)."""
    with open(mcap_path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    ends, total = [], 0
    for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        with open(mcap_path, "rb") as stream:
            stream.seek(index.chunk_start_offset)
            from mcap.stream_reader import StreamReader, breakup_chunk

            chunk = next(StreamReader(stream, skip_magic=True, emit_chunks=True).records)
            total += sum(1 for r in breakup_chunk(chunk) if type(r).__name__ == "Message")
        ends.append((index.chunk_start_offset + index.chunk_length, total))
    return ends


@pytest.mark.parametrize("cut_fraction", [0.05, 0.37, 0.5, 0.81, 0.97])
def test_truncated_anywhere(tmp_path, cut_fraction):
    bag = tmp_path / "bag"
    mcap_path = _make_bag(bag)
    ends = _chunk_ends(mcap_path)
    cut = int(os.path.getsize(mcap_path) * cut_fraction)
    expected = max([count for end, count in ends if end <= cut], default=0)
    with open(mcap_path, "r+b") as f:
        f.truncate(cut)
    (bag / "metadata.yaml").unlink()
    assert sum(1 for _ in read_bag(bag)) == expected
    report = repair(bag)
    assert report.repaired and not report.was_complete and report.messages_recovered == expected
    with rosbags_highlevel.AnyReader([bag], default_typestore=_typestore()) as reader:
        assert reader.message_count == expected
        assert {c.topic for c in reader.connections} == {"/mrm/joint_states", "/mrm/estop", "/mrm/run_info",
                                                        "/mrm/unused"}
        assert all(c.digest.startswith("RIHS01_") for c in reader.connections)
        estop = next(c for c in reader.connections if c.topic == "/mrm/estop")
        assert estop.ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"
        positions = [reader.deserialize(raw, c.msgtype).position[0] for c, _, raw in reader.messages()
                     if c.topic == "/mrm/joint_states"]
    assert positions == [float(k) for k in range(len(positions))]
    assert read_metadata_file(bag)["custom_data"] == {"run_info": "seed: 7\n"}


def test_complete_bag_is_left_alone_and_keep_original(tmp_path):
    bag = tmp_path / "bag"
    mcap_path = _make_bag(bag, n=500)
    before = mcap_path.read_bytes()
    report = repair(bag)
    assert not report.repaired and report.messages_recovered == 500 + 1 + 5 and mcap_path.read_bytes() == before
    with open(mcap_path, "r+b") as f:
        f.truncate(len(before) - 100)  # cut into the summary: all messages still there
    report = repair(bag, keep_original=True)
    assert report.repaired and report.messages_recovered == 506 and report.messages_lost == 0
    assert report.backup is not None and report.backup.read_bytes() == before[:-100]
    assert "recovered 506 messages" in report.summary()


def test_not_a_bag(tmp_path):
    with pytest.raises(BagError, match="not a directory"):
        repair(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="no .mcap"):
        repair(tmp_path / "empty")
