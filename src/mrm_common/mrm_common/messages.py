"""ROS-free CDR encoding of every contract message type (decoding: :mod:`mrm_common.message_decoding`).

Encoders take plain values (stamps in integer nanoseconds, SI units) or the
signal dataclasses of :mod:`mrm_common.signals` and return the CDR bytes a ROS 2
Jazzy publisher would send (little-endian, zero padding). They are hand-written
because they are ≈5× faster than building rosbags message objects and calling
``typestore.serialize_cdr`` (see ``mrm bench``, section ``bag``); tests check them
byte for byte against rosbags and value for value against rclpy. The cycle's signals
(:mod:`mrm_common.signals`) are encoded by :mod:`mrm_common.signal_cdr`, which writes these
encoders' bytes by template.

Contract mapping (topic → type → signal):
  joint_states → sensor_msgs/JointState ← JointStateSample (names ``joint_1..n``)
  wrench → geometry_msgs/WrenchStamped ← WrenchSample (torque = 0; ``estimated`` is not carried)
  intention → trajectory_msgs/JointTrajectory (one point) ← IntentionSample
  intention_cartesian, human/intention_true → geometry_msgs/PointStamped
  joint_<i>/player_state → JointTrajectory, one joint, one point, effort = [û_i2] ← PlayerState
  joint_<i>/effort_command → JointState, one joint, only ``effort`` ← EffortCommand
  joint_<i>/critic → std_msgs/Float64MultiArray ← CriticState: data = [Ŵ_ic…, Ĵ_i, e_ic]; one
      dimension per weight block (label, size, stride = size), then ``cost`` and ``residual`` (size 1)
  estop, enable → std_msgs/Bool; robot_description, run_info → std_msgs/String
  /diagnostics → diagnostic_msgs/DiagnosticArray ← DiagnosticStatusEntry list; /clock → rosgraph_msgs/Clock
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any


from mrm_common.bag import cdr
from mrm_common.errors import ProtocolError

JOINT_STATE = "sensor_msgs/msg/JointState"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
POINT_STAMPED = "geometry_msgs/msg/PointStamped"
FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
BOOL = "std_msgs/msg/Bool"
STRING = "std_msgs/msg/String"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"
CLOCK = "rosgraph_msgs/msg/Clock"
CONTRACT_TYPES = (JOINT_STATE, WRENCH_STAMPED, JOINT_TRAJECTORY, POINT_STAMPED, FLOAT64_MULTI_ARRAY,
                  BOOL, STRING, DIAGNOSTIC_ARRAY, CLOCK)
HEADER_TYPES = frozenset((JOINT_STATE, WRENCH_STAMPED, JOINT_TRAJECTORY, POINT_STAMPED, DIAGNOSTIC_ARRAY))
"""Contract types whose CDR starts with a std_msgs/Header (stamp right after the encapsulation)."""
BASE_FRAME = "base_link"
_EMPTY: tuple[float, ...] = ()
_U32x2 = struct.Struct("<II")
_BOOL = (cdr.ENCAPSULATION_CDR_LE + b"\x00", cdr.ENCAPSULATION_CDR_LE + b"\x01")


@dataclass(slots=True)
class DiagnosticStatusEntry:
    """One diagnostic_msgs/DiagnosticStatus: level 0 OK, 1 WARN, 2 ERROR, 3 STALE."""

    level: int
    name: str
    message: str = ""
    hardware_id: str = ""
    values: Mapping[str, str] = field(default_factory=dict)


@lru_cache(maxsize=64)
def joint_names(n: int) -> tuple[str, ...]:
    """Contract joint names ``joint_1`` … ``joint_n``."""
    return tuple(f"joint_{i}" for i in range(1, n + 1))


# ---------------------------------------------------------------- plain-value encoders
def encode_joint_state(stamp_ns: int, names: Sequence[str], position: Any = _EMPTY, velocity: Any = _EMPTY,
                       effort: Any = _EMPTY, frame_id: str = "", frame_repeats: bool = True) -> bytes:
    """sensor_msgs/JointState; arrays in rad, rad/s, N·m (empty arrays allowed); ``frame_repeats`` False for
    a frame_id that changes every message (kept out of the encoder's caches)."""
    buf = cdr.new_buffer()
    cdr.put_header_and_names(buf, stamp_ns, frame_id, names, frame_repeats)
    cdr.put_f64_seqs(buf, position, velocity, effort)
    return bytes(buf)


def encode_wrench_stamped(stamp_ns: int, force: Any, torque: Any = (0.0, 0.0, 0.0),
                          frame_id: str = BASE_FRAME) -> bytes:
    """geometry_msgs/WrenchStamped; force [N] and torque [N·m], 3 values each."""
    buf = cdr.new_buffer()
    cdr.put_header(buf, stamp_ns, frame_id)
    cdr.put_f64_fixed(buf, _three(force, "force"))
    buf += cdr.f64_bytes(_three(torque, "torque"))[0]
    return bytes(buf)


def encode_joint_trajectory(stamp_ns: int, names: Sequence[str], positions: Any = _EMPTY,
                            velocities: Any = _EMPTY, accelerations: Any = _EMPTY, effort: Any = _EMPTY,
                            time_from_start_ns: int = 0, frame_id: str = "") -> bytes:
    """trajectory_msgs/JointTrajectory with exactly one JointTrajectoryPoint."""
    buf = cdr.new_buffer()
    cdr.put_header_and_names(buf, stamp_ns, frame_id, names)
    cdr.put_uint32(buf, 1)
    cdr.put_f64_seqs(buf, positions, velocities, accelerations, effort)
    cdr.put_time(buf, time_from_start_ns)
    return bytes(buf)


def encode_point_stamped(stamp_ns: int, point: Any, frame_id: str = BASE_FRAME) -> bytes:
    """geometry_msgs/PointStamped; point [m], 3 values."""
    buf = cdr.new_buffer()
    cdr.put_header(buf, stamp_ns, frame_id)
    cdr.put_f64_fixed(buf, _three(point, "point"))
    return bytes(buf)


def encode_float64_multi_array(data: Any, dims: Sequence[tuple[str, int, int]] = (), data_offset: int = 0) -> bytes:
    """std_msgs/Float64MultiArray; ``dims`` are (label, size, stride) triples."""
    buf = bytearray(_layout_bytes(tuple((str(a), int(b), int(c)) for a, b, c in dims), int(data_offset)))
    cdr.put_f64_seq(buf, data)
    return bytes(buf)


def encode_bool(value: bool) -> bytes:
    """std_msgs/Bool."""
    return _BOOL[1 if value else 0]


def encode_string(text: str) -> bytes:
    """std_msgs/String (UTF-8)."""
    buf = cdr.new_buffer()
    cdr.put_string(buf, text)
    return bytes(buf)


def encode_diagnostic_array(stamp_ns: int, statuses: Sequence[DiagnosticStatusEntry], frame_id: str = "") -> bytes:
    """diagnostic_msgs/DiagnosticArray."""
    buf = cdr.new_buffer()
    cdr.put_header(buf, stamp_ns, frame_id)
    cdr.put_uint32(buf, len(statuses))
    for status in statuses:
        buf.append(int(status.level) & 0xFF)
        cdr.put_string(buf, status.name)
        cdr.put_string(buf, status.message)
        cdr.put_string(buf, status.hardware_id)
        cdr.put_uint32(buf, len(status.values))
        for key, value in status.values.items():
            cdr.put_string(buf, str(key))
            cdr.put_string(buf, str(value))
    return bytes(buf)


def encode_clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    buf = cdr.new_buffer()
    cdr.put_time(buf, stamp_ns)
    return bytes(buf)


@lru_cache(maxsize=256)
def _layout_bytes(dims: tuple[tuple[str, int, int], ...], data_offset: int = 0) -> bytes:
    """Encapsulation header + MultiArrayLayout, cached (the layout repeats every cycle)."""
    buf = cdr.new_buffer()
    cdr.put_uint32(buf, len(dims))
    for label, size, stride in dims:
        cdr.put_string(buf, label)
        cdr.align(buf, 4)
        buf += _U32x2.pack(size, stride)
    cdr.put_uint32(buf, data_offset)
    return bytes(buf)


def _three(values: Any, what: str) -> Any:
    if len(values) != 3:
        raise ProtocolError(f"{what} must have 3 components, got {len(values)}")
    return values
