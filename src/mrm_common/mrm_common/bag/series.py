"""numpy time series of the contract topics of a bag (for reports, metrics and replay checks).

``read_series(path)`` returns one :class:`TopicSeries` per topic. Numeric fields are
arrays with one row per message; rows of differing length are padded with NaN.

Fields per type:
  JointState: position, velocity, effort (N×n); ``names`` = joint names of the first message
  JointTrajectory: positions, velocities, accelerations, effort (first point, N×n), time_from_start_ns
  WrenchStamped: force, torque (N×3);  PointStamped: point (N×3)
  Float64MultiArray: data (N×p); ``names`` = dimension labels, ``sizes`` in ``fields["dim_sizes"]``
  Bool: data (N,) bool;  Clock: only ``stamp_ns``
  String, DiagnosticArray: the decoded messages in ``values`` (``data`` strings for String)
``stamp_ns`` is the header stamp (Clock: its time), else the log time.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mrm_common.bag.columns import decode_columns
from mrm_common.bag.reader import RawMessage, decode, iter_raw

_ARRAY_FIELDS = {
    "sensor_msgs/msg/JointState": ("position", "velocity", "effort"),
    "trajectory_msgs/msg/JointTrajectory": ("positions", "velocities", "accelerations", "effort"),
}


@dataclass
class TopicSeries:
    """All messages of one topic as arrays (see module docstring for the fields per type)."""

    topic: str
    msgtype: str
    log_time_ns: np.ndarray
    stamp_ns: np.ndarray
    names: tuple[str, ...] = ()
    fields: dict[str, np.ndarray] = field(default_factory=dict)
    values: list[Any] = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.log_time_ns.shape[0])

    @property
    def t(self) -> np.ndarray:
        """Stamps in seconds relative to the first one [s]."""
        if len(self) == 0:
            return np.zeros(0)
        return (self.stamp_ns - self.stamp_ns[0]) * 1e-9


def _stack(rows: list[Any]) -> np.ndarray:
    """Rows of possibly different length → (N, max_len) float array, NaN-padded."""
    width = max((len(r) for r in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for i, row in enumerate(rows):
        if len(row):
            out[i, : len(row)] = row
    return out


class _Collector:
    def __init__(self, topic: str, msgtype: str) -> None:
        self.topic, self.msgtype = topic, msgtype
        self.log: list[int] = []
        self.stamp: list[int] = []
        self.rows: dict[str, list[Any]] = {}
        self.names: tuple[str, ...] | None = None
        self.values: list[Any] = []

    def add(self, log_time_ns: int, msg: Any) -> None:
        self.log.append(log_time_ns)
        stamp_src = msg.header.stamp if hasattr(msg, "header") else getattr(msg, "clock", None)
        self.stamp.append(log_time_ns if stamp_src is None else stamp_src.sec * 1_000_000_000 + stamp_src.nanosec)
        kind = self.msgtype
        if kind == "sensor_msgs/msg/JointState":
            self._row(msg, _ARRAY_FIELDS[kind], tuple(msg.name))
        elif kind == "trajectory_msgs/msg/JointTrajectory":
            point = msg.points[0] if msg.points else None
            for name in _ARRAY_FIELDS[kind]:
                self.rows.setdefault(name, []).append(getattr(point, name) if point is not None else ())
            tfs = point.time_from_start if point is not None else None
            self.rows.setdefault("time_from_start_ns", []).append(
                (tfs.sec * 1_000_000_000 + tfs.nanosec,) if tfs is not None else ())
            self._names(tuple(msg.joint_names))
        elif kind == "geometry_msgs/msg/WrenchStamped":
            f, t = msg.wrench.force, msg.wrench.torque
            self.rows.setdefault("force", []).append((f.x, f.y, f.z))
            self.rows.setdefault("torque", []).append((t.x, t.y, t.z))
        elif kind == "geometry_msgs/msg/PointStamped":
            p = msg.point
            self.rows.setdefault("point", []).append((p.x, p.y, p.z))
        elif kind == "std_msgs/msg/Float64MultiArray":
            self.rows.setdefault("data", []).append(msg.data)
            self.rows.setdefault("dim_sizes", []).append([d.size for d in msg.layout.dim])
            self._names(tuple(d.label for d in msg.layout.dim))
        elif kind == "std_msgs/msg/Bool":
            self.values.append(bool(msg.data))
        elif kind == "std_msgs/msg/String":
            self.values.append(msg.data)
        elif kind != "rosgraph_msgs/msg/Clock":
            self.values.append(msg)

    def _row(self, msg: Any, names: tuple[str, ...], labels: tuple[str, ...]) -> None:
        for name in names:
            self.rows.setdefault(name, []).append(getattr(msg, name))
        self._names(labels)

    def _names(self, names: tuple[str, ...]) -> None:
        if self.names is None:
            self.names = names

    def result(self) -> TopicSeries:
        fields = {name: _stack(rows) for name, rows in self.rows.items()}
        if "time_from_start_ns" in fields:
            fields["time_from_start_ns"] = fields["time_from_start_ns"][:, 0] if len(self.log) else np.zeros(0)
        if self.msgtype == "std_msgs/msg/Bool":
            fields["data"] = np.array(self.values, dtype=bool)
        return TopicSeries(self.topic, self.msgtype, np.array(self.log, dtype=np.int64),
                           np.array(self.stamp, dtype=np.int64), self.names or (), fields, self.values)


def read_series(path: Path | str, topics: Iterable[str] | None = None) -> dict[str, TopicSeries]:
    """One TopicSeries per topic of the bag (optionally only ``topics``), in log order of the file.

    A topic whose messages share one layout is decoded by columns (:mod:`mrm_common.bag.columns`),
    any other message by message with rosbags; the result is the same."""
    raws: dict[str, list[RawMessage]] = {}
    for raw in iter_raw(path, topics):
        group = raws.get(raw.topic)
        if group is None:
            group = raws[raw.topic] = []
        group.append(raw)
    out: dict[str, TopicSeries] = {}
    known: set[str] = set()
    for topic, group in raws.items():
        msgtype = group[0].msgtype
        log = np.array([r.log_time_ns for r in group], dtype=np.int64)
        cols = decode_columns(msgtype, [r.data for r in group]) if all(r.msgtype == msgtype for r in group) else None
        if cols is not None:
            stamp = cols.stamp_ns if cols.stamp_ns is not None else log.copy()
            out[topic] = TopicSeries(topic, msgtype, log, stamp, cols.names, cols.fields, cols.values)
            continue
        collector = _Collector(topic, msgtype)
        for raw in group:
            collector.add(raw.log_time_ns, decode(raw, known).message)
        out[topic] = collector.result()
    return out
