"""Message definitions, type hashes and the rosbags type store for the bag writer.

The schema of each MCAP channel is the "complete message definition" in
``ros2msg`` encoding exactly as rosbag2 builds it (rosbag2_cpp
``LocalMessageDefinitionSource``): the root ``.msg`` text, then for every
dependency (depth first, in sorted order, each once) a line of 80 ``=``, a line
``MSG: <type as written in the field>`` and that type's ``.msg`` text. The
``.msg`` files are looked up in ``share/<pkg>/msg/`` of ``AMENT_PREFIX_PATH``
and of this Python environment (the PyPI message wheels install them there).
Without them, or if the local files do not hash to the Jazzy type hash, the
definition rosbags generates (same structure, no comments) is used.

Type hashes (RIHS01) come from rosbags' Stores.ROS2_JAZZY type store; the tests
check them against the ``type_hashes`` rclpy's type support ships.
"""

from __future__ import annotations

import os
import re
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any

from mrm_common.errors import BagError

SEPARATOR = "=" * 80 + "\n"
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
                         "int32", "uint32", "int64", "uint64", "string", "wstring"})


@lru_cache(maxsize=1)
def typestore() -> Any:
    """The rosbags type store for ROS 2 Jazzy (created once)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def normalise_msgtype(msgtype: str) -> str:
    """``pkg/Name`` or ``pkg/msg/Name`` → ``pkg/msg/Name``; BagError if malformed or unknown."""
    parts = msgtype.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    full = "/".join(parts)
    if len(parts) != 3 or not all(parts):
        raise BagError(f"message type {msgtype!r} is not of the form pkg/msg/Name")
    if full not in typestore().types:
        raise BagError(f"message type {full!r} is not known to the ROS 2 Jazzy type store")
    return full


@lru_cache(maxsize=None)
def type_hash(msgtype: str) -> str:
    """RIHS01 type description hash of ``pkg/msg/Name``."""
    return str(typestore().hash_rihs01(normalise_msgtype(msgtype)))


def _share_dirs() -> list[Path]:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return [Path(p) / "share" for p in prefixes]


def _msg_file(dep: str) -> Path | None:
    parts = dep.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3:
        return None
    for share in _share_dirs():
        candidate = share / parts[0] / parts[1] / f"{parts[2]}.msg"
        if candidate.is_file():
            return candidate
    return None


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for match in _FIELD_TYPE.finditer(text):
        name = match.group(1)
        if name in _PRIMITIVES:
            continue
        deps.add(name if "/" in name else f"{package}/{name}")
    return sorted(deps)


def _local_definition(msgtype: str) -> str | None:
    """rosbag2-style complete definition from local .msg files, or None if any file is missing."""
    seen: set[str] = set()

    def append(dep: str, depth: int) -> str:
        path = _msg_file(dep)
        if path is None or depth <= 0:
            raise FileNotFoundError(dep)
        text = path.read_text(encoding="utf-8")
        result = text
        for sub in _dependencies(text, dep.split("/")[0]):
            if sub not in seen:
                seen.add(sub)
                result += "\n" + SEPARATOR + f"MSG: {sub}\n" + append(sub, depth - 1)
        return result

    try:
        return append(msgtype, 50)
    except (FileNotFoundError, OSError, UnicodeDecodeError):
        return None


def _hash_of_definition(text: str, msgtype: str) -> str | None:
    """RIHS01 hash of ``msgtype`` as parsed from a complete definition (None if unparsable)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    try:
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(text, msgtype))
        return str(store.hash_rihs01(msgtype))
    except Exception:  # noqa: BLE001 - a foreign .msg that rosbags cannot parse (any of its errors): use the generated definition
        return None


@lru_cache(maxsize=None)
def message_definition(msgtype: str) -> str:
    """Complete ``ros2msg`` definition of ``pkg/msg/Name`` (root first, then dependencies)."""
    full = normalise_msgtype(msgtype)
    local = _local_definition(full)
    if local is not None and _hash_of_definition(local, full) == type_hash(full):
        return local
    text, _ = typestore().generate_msgdef(full, ros_version=2)
    return str(text)
