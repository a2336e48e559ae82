"""rosbag2 ``metadata.yaml`` (version 9) and the MCAP ``rosbag2`` metadata record.

Both carry the same ``rosbag2_bagfile_information`` mapping: rosbag2's MCAP
storage plugin writes it, YAML-serialised, as the ``serialized_metadata`` entry
of an MCAP Metadata record named ``rosbag2`` (next to ``ros_distro``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

VERSION = 9
ROS_DISTRO = "jazzy"
STORAGE = "mcap"
METADATA_FILE = "metadata.yaml"
RECORD_NAME = "rosbag2"


@dataclass(frozen=True, slots=True)
class TopicRecord:
    """What metadata.yaml says about one topic."""

    name: str
    msgtype: str
    qos_profiles: list[dict[str, Any]]
    type_hash: str
    message_count: int


def bagfile_information(file_name: str, topics: Sequence[TopicRecord], start_ns: int, end_ns: int,
                        custom_data: Mapping[str, str] | None) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping for a single-file bag."""
    count = sum(t.message_count for t in topics)
    if count == 0:
        start_ns = end_ns = 0
    duration = {"nanoseconds": max(0, end_ns - start_ns)}
    starting = {"nanoseconds_since_epoch": start_ns}
    return {
        "version": VERSION,
        "storage_identifier": STORAGE,
        "duration": duration,
        "starting_time": starting,
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": t.qos_profiles,
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.message_count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": dict(starting), "duration": dict(duration),
                   "message_count": count}],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": ROS_DISTRO,
    }


def dump_yaml(data: Any) -> str:
    """YAML text in block style, keys in rosbag2's order."""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False, allow_unicode=True)


def record_data(info: Mapping[str, Any]) -> dict[str, str]:
    """Key/values of the MCAP ``rosbag2`` metadata record."""
    return {"serialized_metadata": dump_yaml(dict(info)), "ros_distro": ROS_DISTRO}


def write_metadata_file(bag_dir: Path, info: Mapping[str, Any]) -> Path:
    """Write ``metadata.yaml`` atomically (temp file + rename); OSError on failure."""
    target = bag_dir / METADATA_FILE
    tmp = bag_dir / (METADATA_FILE + ".tmp")
    with open(tmp, "w", encoding="utf-8") as out:
        out.write(dump_yaml({"rosbag2_bagfile_information": dict(info)}))
        out.flush()
        os.fsync(out.fileno())
    os.replace(tmp, target)
    return target


def read_metadata_file(bag_dir: Path) -> dict[str, Any] | None:
    """The ``rosbag2_bagfile_information`` mapping of a bag directory, or None if absent/unreadable."""
    try:
        data = yaml.safe_load((bag_dir / METADATA_FILE).read_text(encoding="utf-8"))
        info = data["rosbag2_bagfile_information"]
        return info if isinstance(info, dict) else None
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return None
