"""BagWriter output checked with rosbags (AnyReader, Stores.ROS2_JAZZY), the mcap reader and rclpy."""

from __future__ import annotations

import errno
import json
import sys
from pathlib import Path

import pytest
import yaml
from bag_cases import contract_cases, same_values
from mcap.reader import make_reader
from mcap.records import Footer, Message
from mcap.stream_reader import StreamReader

from mrm_common.bag import BagWriter, TopicSpec, iter_raw, read_bag
from mrm_common.bag import _file as bag_file
from mrm_common.errors import BagError
from mrm_common.messages import BOOL, JOINT_STATE, encode_bool, encode_joint_state

rosbags_highlevel = pytest.importorskip("rosbags.highlevel")
RUN_INFO = "scenario: nominal\nseed: 3\n"


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _rclpy_hash(msgtype: str) -> str:
    """The RIHS01 hash rclpy's type support ships (share/<pkg>/msg/<Name>.json), independent of rosbags."""
    pkg, _, name = msgtype.split("/")
    for share in (Path(sys.prefix) / "share",):
        file = share / pkg / "msg" / f"{name}.json"
        if file.is_file():
            hashes = json.loads(file.read_text())["type_hashes"]
            return next(h["hash_string"] for h in hashes if h["type_name"] == msgtype)
    pytest.skip(f"no type description JSON for {msgtype}")


@pytest.fixture
def full_bag(tmp_path):
    """A bag with one topic per contract case, written with compression off."""
    cases = contract_cases()
    specs = [TopicSpec(f"/mrm/t{i}", c[0], "transient_local" if c[0] == BOOL else "default")
             for i, c in enumerate(cases)]
    path = tmp_path / "run"
    with BagWriter(path, specs, run_info=RUN_INFO, custom_data={"mrm_version": "0.1"}) as writer:
        for k in range(3):
            for i, case in enumerate(cases):
                writer.write(f"/mrm/t{i}", 1_000_000_000 + 1000 * k + i, case[1])
    return path, cases, specs


def test_rosbags_reads_everything(full_bag):
    path, cases, specs = full_bag
    with rosbags_highlevel.AnyReader([path], default_typestore=_typestore()) as reader:
        assert reader.message_count == 3 * len(cases)
        by_topic = {c.topic: c for c in reader.connections}
        for i, (msgtype, cdr, ros, _) in enumerate(cases):
            conn = by_topic[f"/mrm/t{i}"]
            assert conn.msgtype == msgtype and conn.msgcount == 3
            assert conn.digest == _typestore().hash_rihs01(msgtype) == _rclpy_hash(msgtype)
            qos = conn.ext.offered_qos_profiles[0]
            assert qos.durability.name == ("TRANSIENT_LOCAL" if msgtype == BOOL else "VOLATILE")
            assert qos.reliability.name == "RELIABLE" and qos.depth == (1 if msgtype == BOOL else 10)
        seen = 0
        for conn, _, raw in reader.messages():
            i = int(conn.topic[6:])
            assert bytes(raw) == cases[i][1]
            same_values(reader.deserialize(raw, conn.msgtype), cases[i][2])
            seen += 1
        assert seen == 3 * len(cases)


def test_rclpy_decodes_what_is_in_the_bag(full_bag):
    serialization = pytest.importorskip("rclpy.serialization")
    path, cases, _ = full_bag
    count = 0
    for raw, msg in zip(iter_raw(path), read_bag(path)):
        case = cases[int(msg.topic[6:])]
        same_values(serialization.deserialize_message(raw.data, type(case[3])), case[3])
        same_values(msg.message, case[2])
        count += 1
    assert count == 3 * len(cases)


def test_mcap_layout_matches_rosbag2(full_bag):
    path, cases, specs = full_bag
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == 3 * len(cases)
    assert info["custom_data"] == {"mrm_version": "0.1", "run_info": RUN_INFO}
    assert info["duration"]["nanoseconds"] == 2000 + len(cases) - 1
    assert info["starting_time"]["nanoseconds_since_epoch"] == 1_000_000_000
    mcap_file = path / info["relative_file_paths"][0]
    with open(mcap_file, "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == 3 * len(cases)
        for schema in summary.schemas.values():
            assert schema.encoding == "ros2msg"
            from rosbags.typesys import Stores, get_types_from_msg, get_typestore

            store = get_typestore(Stores.EMPTY)
            store.register(get_types_from_msg(schema.data.decode(), schema.name))
            assert store.hash_rihs01(schema.name) == _rclpy_hash(schema.name)
        for channel in summary.channels.values():
            msgtype = summary.schemas[channel.schema_id].name
            assert channel.message_encoding == "cdr"
            assert channel.metadata["topic_type_hash"] == _rclpy_hash(msgtype)
            profiles = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert profiles[0]["history"] == "keep_last" and profiles[0]["reliability"] == "reliable"
        records = {m.name: m.metadata for m in reader.iter_metadata()}
        assert records["rosbag2"]["ros_distro"] == "jazzy"
        assert yaml.safe_load(records["rosbag2"]["serialized_metadata"]) == info
        assert sum(1 for _ in reader.iter_messages()) == 3 * len(cases)


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
@pytest.mark.parametrize("threaded", [False, True])
def test_compression_and_threaded_modes(tmp_path, compression, threaded):
    path = tmp_path / "bag"
    topics = [TopicSpec("/mrm/joint_states", "sensor_msgs/JointState"), TopicSpec("/mrm/estop", BOOL)]
    with BagWriter(path, topics, chunk_size=4096,
                   compression=compression, threaded=threaded) as writer:
        for k in range(2000):
            writer.write("/mrm/joint_states", k * 1_000_000, encode_joint_state(k, ("joint_1",), (k,), (), ()))
        writer.write("/mrm/estop", 5, encode_bool(True))  # out of log-time order, other channel
    with rosbags_highlevel.AnyReader([path], default_typestore=_typestore()) as reader:
        positions = [reader.deserialize(raw, c.msgtype).position[0] for c, _, raw in reader.messages()
                     if c.topic == "/mrm/joint_states"]
    assert positions == [float(k) for k in range(2000)]
    mcap_file = next(path.glob("*.mcap"))
    with open(mcap_file, "rb") as stream:  # seeking reader: summary, chunk indexes, message indexes
        reader = make_reader(stream)
        assert reader.get_summary().statistics.chunk_count > 10
        times = [m.log_time for _, _, m in reader.iter_messages(log_time_order=True)]
        assert times == sorted(times) and times[:2] == [0, 5] and len(times) == 2001
        assert [m.log_time for _, _, m in reader.iter_messages(topics=["/mrm/estop"])] == [5]
    with open(mcap_file, "rb") as stream:  # streaming reader with CRC checks, to the footer
        records = list(StreamReader(stream, validate_crcs=True).records)
    assert sum(isinstance(r, Message) for r in records) == 2001 and isinstance(records[-1], Footer)


def test_bad_paths_and_topics(tmp_path):
    (tmp_path / "exists").mkdir()
    with pytest.raises(BagError, match="exists"):
        BagWriter(tmp_path / "exists", [])
    (tmp_path / "file").write_text("x")
    with pytest.raises(BagError, match="cannot create"):
        BagWriter(tmp_path / "file" / "bag", [])
    with pytest.raises(BagError, match="bytes free"):
        BagWriter(tmp_path / "full", [], min_free_bytes=2**62)
    for spec, match in [(TopicSpec("mrm/x", BOOL), "absolute"), (TopicSpec("/x", "std_msgs/Nope"), "not known"),
                        (TopicSpec("/x", BOOL, qos="fast"), "QoS preset"), (TopicSpec("/x", "Bool"), "form")]:
        with pytest.raises(BagError, match=match):
            BagWriter(tmp_path / "bad", [spec])
        assert not (tmp_path / "bad").exists()  # nothing left behind: the same path can be retried
    with pytest.raises(BagError, match="twice"):
        BagWriter(tmp_path / "dup", [TopicSpec("/x", BOOL), TopicSpec("/x", BOOL)])


def test_bad_writes(tmp_path):
    with BagWriter(tmp_path / "b", [TopicSpec("/x", BOOL)]) as writer:
        with pytest.raises(BagError, match="not registered"):
            writer.write("/y", 0, encode_bool(True))
        with pytest.raises(BagError, match="integer ns"):
            writer.write("/x", 1.5, encode_bool(True))
        with pytest.raises(BagError, match=r"\[0, 2\^64\)"):
            writer.write("/x", -1, encode_bool(True))
        with pytest.raises(BagError, match="CDR bytes"):
            writer.write("/x", 0, "text")
        writer.write("/x", 5, encode_bool(True))
    with pytest.raises(BagError, match="closed"):
        writer.write("/x", 6, encode_bool(True))
    assert [m.log_time_ns for m in read_bag(tmp_path / "b")] == [5]


class _DiskFull:
    """os.write replacement that fails with ENOSPC once ``budget`` bytes have been written."""

    def __init__(self, budget: int, real):
        self.budget, self.real, self.failures = budget, real, 0

    def __call__(self, fd, data):
        if self.budget < len(data):
            self.failures += 1
            written = self.real(fd, bytes(data[: max(self.budget, 0)]))  # a torn partial write
            self.budget = 0
            if written:
                return written
            raise OSError(errno.ENOSPC, "No space left on device")
        self.budget -= len(data)
        return self.real(fd, data)


@pytest.mark.parametrize("space_comes_back", [False, True])
def test_disk_full_raises_at_once_and_keeps_what_was_written(tmp_path, monkeypatch, space_comes_back):
    full = _DiskFull(60_000, bag_file.os.write)
    monkeypatch.setattr(bag_file.os, "write", full)
    path = tmp_path / "bag"
    writer = BagWriter(path, [TopicSpec("/mrm/joint_states", JOINT_STATE)], chunk_size=8192)
    written = 0
    with pytest.raises(BagError, match="No space left"):
        for k in range(100_000):
            writer.write("/mrm/joint_states", k + 1, encode_joint_state(k, ("joint_1",), (k,), (k,), (k,)))
            written += 1
    assert full.failures >= 1 and written < 100_000
    with pytest.raises(BagError, match="No space left"):  # the writer stays failed
        writer.write("/mrm/joint_states", 10**9, encode_joint_state(0, ("joint_1",), (), (), ()))
    if space_comes_back:
        full.budget = 10**9
    writer.close()
    kept = [m.message.position[0] for m in read_bag(path)]
    assert kept == [float(k) for k in range(len(kept))]  # an unbroken prefix
    assert written - len(kept) < 8192 // 60  # lost at most the chunk being built (≥ 60 B per message)
    if space_comes_back:  # footer and metadata.yaml written: rosbags opens it directly
        with rosbags_highlevel.AnyReader([path], default_typestore=_typestore()) as reader:
            assert reader.message_count == len(kept)
            assert sum(1 for _ in reader.messages()) == len(kept)
    else:
        assert not (path / "metadata.yaml").exists()


def test_chunk_age_flushes_to_disk(tmp_path):
    path = tmp_path / "bag"
    writer = BagWriter(path, [TopicSpec("/x", BOOL)], max_chunk_age_s=0.0)
    for k in range(5):
        writer.write("/x", k, encode_bool(k % 2 == 0))
        assert len(list(read_bag(path))) == k + 1  # on disk although the bag is not closed
    writer.close()


_FILL_SCRIPT = """
import json, sys
from mrm_common.bag import BagWriter, TopicSpec, read_bag
from mrm_common.errors import BagError
from mrm_common.messages import encode_joint_state
path, written, error = sys.argv[1] + "/bag", 0, ""
writer = BagWriter(path, [TopicSpec("/mrm/joint_states", "sensor_msgs/msg/JointState")], chunk_size=4096,
                   min_free_bytes=0)
try:
    for k in range(10**6):
        writer.write("/mrm/joint_states", k + 1, encode_joint_state(k, ("joint_1",), (k,), (), ()))
        written += 1
except BagError as exc:
    error = str(exc)
writer.close()
kept = [m.message.position[0] for m in read_bag(path)]
print(json.dumps({"written": written, "kept": len(kept), "prefix": kept == list(range(len(kept))), "error": error}))
"""


def test_real_full_tmpfs(tmp_path):
    """A 256 KiB tmpfs in a private mount namespace really runs out of space."""
    import shutil
    import subprocess

    if shutil.which("unshare") is None:
        pytest.skip("unshare not available")
    mount_point = tmp_path / "small"
    mount_point.mkdir()
    cmd = (f"mount -t tmpfs -o size=256k tmpfs {mount_point} && "
           f"{sys.executable} -c '{_FILL_SCRIPT}' {mount_point}")
    proc = subprocess.run(["unshare", "-m", "sh", "-c", cmd], capture_output=True, text=True, timeout=120)
    if proc.returncode != 0 and "mount" in proc.stderr and "Traceback" not in proc.stderr:
        pytest.skip(f"cannot mount a private tmpfs here: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert "No space left" in result["error"]
    assert result["prefix"] and 0 < result["kept"] <= result["written"]
    assert result["written"] - result["kept"] < 4096 // 50 + 1  # at most the chunk being built
