"""Repair a bag cut short (SIGKILL, power loss, full disk) into a complete rosbag2 bag.

The MCAP is read sequentially up to its last complete record (a chunk counts only
whole and with a matching CRC); everything read is rewritten — schemas and channel
metadata verbatim, messages with their times and sequence numbers — into a new MCAP
with summary, footer and ``rosbag2`` metadata record, which then replaces the old one;
``metadata.yaml`` is rewritten from what was recovered. ``custom_data`` is kept from
the old metadata.yaml or ``rosbag2`` record, else ``run_info`` is taken from a recorded
``…/run_info`` topic.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mrm_common.bag import metadata as meta
from mrm_common.bag._file import DirectFile
from mrm_common.bag.mcap_file import McapFileWriter
from mrm_common.bag.msgdefs import type_hash
from mrm_common.bag.reader import McapScan, mcap_files
from mrm_common.errors import BagError


@dataclass
class RepairReport:
    """What :func:`repair` found and did."""

    bag: Path
    mcap_file: Path
    repaired: bool
    was_complete: bool
    stop_reason: str | None
    messages_recovered: int
    chunks_recovered: int
    bytes_dropped: int
    messages_expected: int | None = None
    per_topic: dict[str, int] = field(default_factory=dict)
    backup: Path | None = None
    had_summary: bool = False

    @property
    def messages_lost(self) -> int | None:
        """Messages the old metadata promised but the file did not hold (None if unknown)."""
        return None if self.messages_expected is None else max(0, self.messages_expected - self.messages_recovered)

    def summary(self) -> str:
        """One line for humans."""
        if not self.repaired:
            return f"{self.bag}: already complete ({self.messages_recovered} messages), nothing to repair"
        lost = "" if self.messages_lost is None else f", {self.messages_lost} lost"
        return (f"{self.bag}: recovered {self.messages_recovered} messages in {self.chunks_recovered} chunks"
                f"{lost}; dropped {self.bytes_dropped} trailing bytes ({self.stop_reason or 'complete'})")


def _custom_data(bag_dir: Path, scan: McapScan) -> dict[str, str] | None:
    old = meta.read_metadata_file(bag_dir)
    if old and old.get("custom_data"):
        return {str(k): str(v) for k, v in old["custom_data"].items()}
    record = scan.metadata.get(meta.RECORD_NAME)
    if record and "serialized_metadata" in record:
        try:
            info = yaml.safe_load(record["serialized_metadata"]) or {}
            if info.get("custom_data"):
                return {str(k): str(v) for k, v in info["custom_data"].items()}
        except yaml.YAMLError:
            pass
    return None


def _expected_count(bag_dir: Path) -> int | None:
    old = meta.read_metadata_file(bag_dir)
    if old and isinstance(old.get("message_count"), int):
        return int(old["message_count"])
    return None


def _profiles(channel: Any) -> list[dict[str, Any]]:
    try:
        loaded = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]")
        return loaded if isinstance(loaded, list) else []
    except yaml.YAMLError:
        return []


def _hash(channel: Any, msgtype: str) -> str:
    if channel.metadata.get("topic_type_hash"):
        return str(channel.metadata["topic_type_hash"])
    try:
        return type_hash(msgtype)
    except BagError:
        return ""


def repair(path: Path | str, *, keep_original: bool = False, chunk_size: int = 256 * 1024,
           force: bool = False) -> RepairReport:
    """Rewrite the bag at ``path`` (directory) from everything readable in its MCAP.

    Args:
        path: the bag directory.
        keep_original: keep the damaged file as ``<file>.damaged``.
        chunk_size: chunk size of the rewritten MCAP [bytes].
        force: rewrite even a bag that is already complete.

    Raises:
        BagError: no bag there, a split bag (several MCAP files), or the new file cannot be written.
    """
    bag_dir = Path(path)
    if not bag_dir.is_dir():
        raise BagError(f"bag {bag_dir} is not a directory")
    files = mcap_files(bag_dir)
    if len(files) != 1:
        raise BagError(f"bag {bag_dir} has {len(files)} MCAP files; only single-file bags can be repaired")
    source = files[0]
    expected = _expected_count(bag_dir)
    tmp = source.with_name(source.name + ".repair.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    except OSError as exc:
        raise BagError(f"cannot write {tmp}: {exc.strerror or exc}") from exc
    out = DirectFile(fd)
    try:
        report, info = _rewrite(bag_dir, source, out, chunk_size, expected)
    except BaseException:
        out.close()
        tmp.unlink(missing_ok=True)
        raise
    out.close()
    if report.was_complete and report.had_summary and not force and expected == report.messages_recovered:
        tmp.unlink(missing_ok=True)
        report.repaired = False
        return report
    check = McapScan(tmp)
    if sum(1 for _ in check.messages()) != report.messages_recovered or not check.complete:
        tmp.unlink(missing_ok=True)
        raise BagError(f"repair of {bag_dir} produced an inconsistent file; the original is untouched")
    if keep_original:
        report.backup = source.with_name(source.name + ".damaged")
        os.replace(source, report.backup)
    os.replace(tmp, source)
    meta.write_metadata_file(bag_dir, info)
    return report


def _rewrite(bag_dir: Path, source: Path, out: DirectFile, chunk_size: int,
             expected: int | None) -> tuple[RepairReport, dict[str, Any]]:
    scan = McapScan(source)
    writer = McapFileWriter(out, chunk_size)
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    run_info: str | None = None
    started = False
    for channel, message in scan.messages():
        if not started:
            profile = scan.header.profile if scan.header is not None else "ros2"
            writer.start(profile or "ros2", "mrm_common.bag (repaired)")
            started = True
        new_id = channel_ids.get(channel.id)
        if new_id is None:
            new_id = channel_ids[channel.id] = _register(writer, scan, channel, schema_ids)
        writer.add_message(new_id, message.log_time, message.publish_time, message.sequence, message.data)
        if run_info is None and channel.topic.endswith("/run_info"):
            run_info = _decode_string(message.data)
    if not started:
        writer.start("ros2", "mrm_common.bag (repaired)")
    for channel in scan.channels.values():  # channels that never got a message
        if channel.id not in channel_ids:
            channel_ids[channel.id] = _register(writer, scan, channel, schema_ids)
    writer.close_chunk()
    for name, data in scan.metadata.items():
        if name != meta.RECORD_NAME:
            writer.add_metadata(name, data)
    custom = _custom_data(bag_dir, scan) or ({"run_info": run_info} if run_info is not None else None)
    topics = []
    per_topic: dict[str, int] = {}
    for old_id, new_id in channel_ids.items():
        channel = scan.channels[old_id]
        schema = scan.schemas.get(channel.schema_id)
        msgtype = schema.name if schema is not None else ""
        count = writer.channel_counts[new_id]
        per_topic[channel.topic] = count
        topics.append(meta.TopicRecord(channel.topic, msgtype, _profiles(channel), _hash(channel, msgtype), count))
    info = meta.bagfile_information(source.name, topics, writer.start_time, writer.end_time, custom)
    writer.add_metadata(meta.RECORD_NAME, meta.record_data(info))
    writer.finish()
    out.sync()
    size = source.stat().st_size
    report = RepairReport(bag_dir, source, True, scan.complete, scan.stop_reason, writer.message_count, scan.chunks,
                          size - scan.good_offset, expected, per_topic, had_summary=scan.has_summary)
    return report, info


def _register(writer: McapFileWriter, scan: McapScan, channel: Any, schema_ids: dict[int, int]) -> int:
    schema_id = 0
    if channel.schema_id:
        schema_id = schema_ids.get(channel.schema_id, 0)
        if not schema_id:
            schema = scan.schemas.get(channel.schema_id)
            if schema is not None:
                schema_id = schema_ids[channel.schema_id] = writer.register_schema(schema.name, schema.encoding,
                                                                                     schema.data)
    return writer.register_channel(channel.topic, channel.message_encoding, schema_id, dict(channel.metadata))


def _decode_string(data: bytes) -> str | None:
    try:
        length = int.from_bytes(data[4:8], "little")
        return data[8:8 + length - 1].decode("utf-8")
    except (UnicodeDecodeError, ValueError):
        return None
