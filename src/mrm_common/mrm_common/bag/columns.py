"""Columnar decoding: all messages of one topic that share one byte layout, as arrays at once (ROS-free).

A bag's cycle topics repeat one layout: the same joint names, array lengths and points in every
message. Only the stamp, the float64 values and (for ``effort_command``) the characters of
``header.frame_id`` change. :func:`decode_columns` walks the first message to find where those lie
(:class:`~mrm_common.bag.cdr_reader.CdrReader`'s walk, the CDR_LE alignment rules the nodes read by), checks with numpy that every other
message has the same length and the first one's bytes everywhere else, and reads each field as a
column of the stacked bytes. On the main job's bag (286 000 messages) that is ≈ 0.2 µs per message
against ≈ 12 µs for rosbags' generated decoder (``Typestore.deserialize_cdr``) plus the per-message
collection into rows.

Any message that does not fit — another length, other names, more points, a type not listed in
:data:`COLUMNAR_TYPES`, bytes that do not walk — makes :func:`decode_columns` return None, and the
caller decodes the topic message by message (:func:`mrm_common.bag.reader.decode`), so the result is
the same either way (tests/bag/test_columns.py compares both on every topic of a recorded run).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from mrm_common.bag.cdr_reader import CdrReader, Malformed

NS_PER_S = 1_000_000_000

JOINT_STATE, JOINT_TRAJECTORY = "sensor_msgs/msg/JointState", "trajectory_msgs/msg/JointTrajectory"
WRENCH, POINT = "geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/PointStamped"
MULTI_ARRAY, BOOL, CLOCK = "std_msgs/msg/Float64MultiArray", "std_msgs/msg/Bool", "rosgraph_msgs/msg/Clock"
COLUMNAR_TYPES = (JOINT_STATE, JOINT_TRAJECTORY, WRENCH, POINT, MULTI_ARRAY, BOOL, CLOCK)
"""The message types decoded by columns (the contract's cycle topics); every other type per message."""


class Columns(NamedTuple):
    """One topic decoded: header stamps [ns] (None: the type has none), names, numeric fields, values."""

    stamp_ns: np.ndarray | None
    names: tuple[str, ...]
    fields: dict[str, np.ndarray]
    values: list[Any]


class _Unfit(Malformed):
    """The first message does not walk as a type decoded by columns."""


class _Walk(CdrReader):
    """The offsets of the fields of one message, read with :class:`CdrReader`'s alignment and bounds."""

    __slots__ = ("variable", "dims")

    def __init__(self, data: bytes) -> None:
        super().__init__(data)
        self.variable: list[tuple[int, int]] = []  # byte ranges whose content may differ between messages
        self.dims: list[int] = []  # Float64MultiArray: the dimension sizes

    def take(self, n: int, align: int) -> int:
        """The offset of the next ``n`` bytes aligned to ``align``; reads past them."""
        self.o += -(self.o - 4) & (align - 1)
        self._need(n)
        at = self.o
        self.o += n
        return at

    def stamp(self) -> int:
        at = self.take(8, 4)
        self.variable.append((at, at + 8))
        return at

    def doubles(self, count: int | None = None) -> tuple[int, int]:
        """A float64 sequence (``count`` None: length-prefixed) or fixed array: (offset, count)."""
        n = self.u32() if count is None else count
        at = self.take(8 * n, 8) if n else self.o
        self.variable.append((at, at + 8 * n))
        return at, n

    def header(self) -> int:
        at = self.stamp()
        text = self.o + 4  # after the stamp the string's length prefix is aligned already
        self.string()
        self.variable.append((text, self.o - 1))  # frame_id: the credential of effort_command changes every message
        return at


def _walk(msgtype: str, data: bytes) -> tuple[_Walk, int | None, tuple[str, ...], dict[str, tuple[int, int]]]:
    """Walk the first message: (walk, stamp offset, names, field → (offset, count of doubles))."""
    w = _Walk(data)
    fields: dict[str, tuple[int, int]] = {}
    stamp: int | None = None
    names: tuple[str, ...] = ()
    if msgtype == JOINT_STATE:
        stamp, names = w.header(), w.strings()
        for name in ("position", "velocity", "effort"):
            fields[name] = w.doubles()
    elif msgtype == JOINT_TRAJECTORY:
        stamp, names = w.header(), w.strings()
        if w.u32() != 1:
            raise _Unfit("not exactly one trajectory point")
        for name in ("positions", "velocities", "accelerations", "effort"):
            fields[name] = w.doubles()
        fields["time_from_start"] = (w.stamp(), 0)
    elif msgtype == WRENCH:
        stamp = w.header()
        fields["force"], fields["torque"] = w.doubles(3), w.doubles(3)
    elif msgtype == POINT:
        stamp = w.header()
        fields["point"] = w.doubles(3)
    elif msgtype == MULTI_ARRAY:
        labels = []
        for _ in range(w.u32()):
            labels.append(w.string())
            w.dims.append(w.u32())
            w.u32()  # stride
        w.u32()  # data_offset
        names = tuple(labels)
        fields["data"] = w.doubles()
        fields["dim_sizes"] = (-1, len(labels))
    elif msgtype == BOOL:
        at = w.take(1, 1)
        w.variable.append((at, at + 1))
        fields["data"] = (at, 0)
    elif msgtype == CLOCK:
        stamp = w.stamp()
    else:
        raise _Unfit(f"{msgtype} is not decoded by columns")
    return w, stamp, names, fields


def _column(rows: np.ndarray, at: int, size: int, dtype: str) -> np.ndarray:
    return np.ascontiguousarray(rows[:, at:at + size]).view(dtype)


def _time_ns(rows: np.ndarray, at: int) -> np.ndarray:
    sec = _column(rows, at, 4, "<i4")[:, 0].astype(np.int64)
    return sec * NS_PER_S + _column(rows, at + 4, 4, "<u4")[:, 0].astype(np.int64)


def decode_columns(msgtype: str, datas: Sequence[bytes]) -> Columns | None:
    """All of a topic's messages (CDR bytes, in order) as :class:`Columns`, or None when they do not share
    one layout of a :data:`COLUMNAR_TYPES` type (then decode them one by one)."""
    if not datas or msgtype not in COLUMNAR_TYPES:
        return None
    first = datas[0]
    size = len(first)
    try:
        walk, stamp_at, names, spec = _walk(msgtype, first)
    except (Malformed, struct.error):  # _Unfit is a Malformed
        return None
    if any(len(d) != size for d in datas):
        return None
    rows = np.frombuffer(b"".join(datas), dtype=np.uint8).reshape(len(datas), size)
    start = 0
    for a, b in sorted(walk.variable) + [(size, size)]:
        if a > start and not (rows[:, start:a] == rows[0, start:a]).all():
            return None  # other names, lengths or structure somewhere in the topic
        start = max(start, b)
    n = len(datas)
    fields: dict[str, np.ndarray] = {}
    values: list[Any] = []
    for name, (at, count) in spec.items():
        if name == "time_from_start":
            fields["time_from_start_ns"] = _time_ns(rows, at).astype(float)  # as the rows give it: float
        elif name == "dim_sizes":
            fields[name] = np.tile(np.array(walk.dims, dtype=float), (n, 1))
        elif msgtype == BOOL:
            fields[name] = rows[:, at] != 0
            values = fields[name].tolist()
        else:
            fields[name] = _column(rows, at, 8 * count, "<f8") if count else np.full((n, 0), np.nan)
    return Columns(_time_ns(rows, stamp_at) if stamp_at is not None else None, names, fields, values)
