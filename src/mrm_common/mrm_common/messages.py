"""ROS-free CDR encoding and decoding of every contract message type.

Encoders take plain values (stamps in integer nanoseconds, SI units) or the
signal dataclasses of :mod:`mrm_common.signals` and return the CDR bytes a ROS 2
Jazzy publisher would send (little-endian, zero padding). They are hand-written
because they are ≈5× faster than building rosbags message objects and calling
``typestore.serialize_cdr`` (see ``mrm bench``, section ``bag``); tests check them
byte for byte against rosbags and value for value against rclpy.

Decoders use rosbags (Stores.ROS2_JAZZY): :func:`decode` returns the rosbags
message object; the ``*_from_cdr`` helpers return the signal dataclasses.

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

import numpy as np

from mrm_common.bag import cdr
from mrm_common.errors import ProtocolError
from mrm_common.signals import CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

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
_TWO_DOUBLES = struct.Struct("<2d")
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


# ---------------------------------------------------------------- signal encoders
def joint_state_to_cdr(sample: JointStateSample, names: Sequence[str] | None = None) -> bytes:
    """``joint_states``: q, q̇, τ_s of a JointStateSample."""
    return encode_joint_state(sample.stamp_ns, names or joint_names(len(sample.position)),
                              sample.position, sample.velocity, sample.effort)


def wrench_to_cdr(sample: WrenchSample) -> bytes:
    """``wrench``: the human force in ``base_link`` (torque zero)."""
    return encode_wrench_stamped(sample.stamp_ns, sample.force)


def intention_to_cdr(sample: IntentionSample, names: Sequence[str] | None = None) -> bytes:
    """``intention``: q̂, q̂̇, q̂̈ as one trajectory point."""
    return encode_joint_trajectory(sample.stamp_ns, names or joint_names(len(sample.position)),
                                   sample.position, sample.velocity, sample.acceleration)


def intention_cartesian_to_cdr(sample: IntentionSample) -> bytes:
    """``intention_cartesian``: ẑ_Hd [m] in ``base_link``."""
    return encode_point_stamped(sample.stamp_ns, sample.cartesian)


def player_state_to_cdr(state: PlayerState) -> bytes:
    """``joint_<i>/player_state``: q_i, q̇_i, q̈_i, effort = û_i2."""
    return encode_joint_trajectory(state.stamp_ns, (f"joint_{state.joint_index}",), (state.position,),
                                   (state.velocity,), (state.acceleration,), (state.u2,))


def effort_command_to_cdr(command: EffortCommand, credential: str = "") -> bytes:
    """``joint_<i>/effort_command``: effort = γ_i·u_i, position and velocity empty; ``header.frame_id`` =
    the command's credential (:class:`mrm_common.command_authority.CommandSigner`, ``""`` unsigned)."""
    return encode_joint_state(command.stamp_ns, _command_names(command.joint_index), _EMPTY, _EMPTY, (command.effort,),
                              credential, frame_repeats=not credential)


@lru_cache(maxsize=64)
def _command_names(joint_index: int) -> tuple[str]:
    return (f"joint_{joint_index}",)


def critic_layout(critic: CriticState) -> tuple[tuple[str, int, int], ...]:
    """The (label, size, stride) dimensions naming the blocks of ``critic_to_cdr``'s data."""
    blocks = critic.labels or (("weights", len(critic.weights)),)
    return tuple((label, size, size) for label, size in blocks) + (("cost", 1, 1), ("residual", 1, 1))


def critic_to_cdr(critic: CriticState) -> bytes:
    """``joint_<i>/critic``: data = [Ŵ_ic…, Ĵ_i, e_ic] with labelled blocks."""
    raw, count = cdr.f64_bytes(critic.weights)
    if critic.labels and sum(size for _, size in critic.labels) != count:
        raise ProtocolError(f"critic labels {critic.labels} do not add up to {count} weights")
    buf = bytearray(_layout_bytes(critic_layout(critic)))
    cdr.put_f64_raw_seq(buf, raw + _TWO_DOUBLES.pack(critic.cost, critic.residual), count + 2)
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


# ---------------------------------------------------------------- decoders (rosbags)
@lru_cache(maxsize=1)
def typestore() -> Any:
    """The rosbags type store for ROS 2 Jazzy (created once)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def decode(msgtype: str, data: bytes | memoryview) -> Any:
    """CDR bytes → rosbags message object of ``msgtype`` (e.g. ``sensor_msgs/msg/JointState``).

    Unlike ``typestore.deserialize_cdr`` this accepts trailing bytes after the message:
    rclpy's ``serialize_message`` leaves up to 8 of them after empty float64 sequences.
    """
    raw = bytes(data)
    if len(raw) < 4 or raw[:2] not in (b"\x00\x00", b"\x00\x01"):
        raise ProtocolError(f"cannot decode {msgtype}: not a CDR encapsulation header")
    store = typestore()
    try:
        msgdef = store.get_msgdef(msgtype)
        func = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
        message, _ = func(memoryview(raw)[4:], 0, msgdef.cls, store)
    except Exception as exc:  # rosbags raises several types for malformed data
        raise ProtocolError(f"cannot decode {msgtype} from {len(raw)} bytes: {exc}") from exc
    return message


def stamp_ns(msg: Any) -> int:
    """Header stamp (or Time) of a decoded message → integer nanoseconds."""
    time = msg.header.stamp if hasattr(msg, "header") else msg
    return int(time.sec) * cdr.NS_PER_S + int(time.nanosec)


def joint_state_from_cdr(data: bytes) -> JointStateSample:
    """``joint_states`` bytes → JointStateSample."""
    msg = decode(JOINT_STATE, data)
    return JointStateSample(stamp_ns(msg), np.asarray(msg.position, float), np.asarray(msg.velocity, float),
                            np.asarray(msg.effort, float))


def wrench_from_cdr(data: bytes) -> WrenchSample:
    """``wrench`` bytes → WrenchSample (``estimated`` is not in the message: False)."""
    msg = decode(WRENCH_STAMPED, data)
    force = msg.wrench.force
    return WrenchSample(stamp_ns(msg), np.array([force.x, force.y, force.z]))


def intention_from_cdr(trajectory: bytes, cartesian: bytes | None = None) -> IntentionSample:
    """``intention`` (and optionally ``intention_cartesian``) bytes → IntentionSample."""
    msg = decode(JOINT_TRAJECTORY, trajectory)
    if len(msg.points) != 1:
        raise ProtocolError(f"intention must have exactly one point, got {len(msg.points)}")
    point = msg.points[0]
    xyz = np.full(3, np.nan)
    if cartesian is not None:
        p = decode(POINT_STAMPED, cartesian).point
        xyz = np.array([p.x, p.y, p.z])
    return IntentionSample(stamp_ns(msg), np.asarray(point.positions, float), np.asarray(point.velocities, float),
                           np.asarray(point.accelerations, float), xyz)


def player_state_from_cdr(data: bytes) -> PlayerState:
    """``joint_<i>/player_state`` bytes → PlayerState (joint index from the joint name)."""
    msg = decode(JOINT_TRAJECTORY, data)
    if len(msg.points) != 1 or len(msg.joint_names) != 1:
        raise ProtocolError("player_state must have one joint and one point")
    point = msg.points[0]
    values = [point.positions, point.velocities, point.accelerations, point.effort]
    if any(len(v) != 1 for v in values):
        raise ProtocolError("player_state point must have one position, velocity, acceleration and effort")
    return PlayerState(stamp_ns(msg), _joint_index(msg.joint_names[0]), *(float(v[0]) for v in values))


def effort_command_from_cdr(data: bytes) -> EffortCommand:
    """``joint_<i>/effort_command`` bytes → EffortCommand."""
    msg = decode(JOINT_STATE, data)
    if len(msg.name) != 1 or len(msg.effort) != 1:
        raise ProtocolError("effort_command must name one joint and carry one effort")
    return EffortCommand(stamp_ns(msg), _joint_index(msg.name[0]), float(msg.effort[0]))


def critic_from_cdr(data: bytes, joint_index: int, stamp: int = 0) -> CriticState:
    """``joint_<i>/critic`` bytes → CriticState (the message has no stamp: pass the log time)."""
    msg = decode(FLOAT64_MULTI_ARRAY, data)
    dims = [(d.label, int(d.size)) for d in msg.layout.dim]
    values = np.asarray(msg.data, float)
    if len(dims) < 2 or [d[0] for d in dims[-2:]] != ["cost", "residual"] or sum(s for _, s in dims) != len(values):
        raise ProtocolError(f"critic layout {dims} does not describe {len(values)} values")
    blocks = tuple(dims[:-2])
    labels = () if blocks == (("weights", len(values) - 2),) else blocks
    return CriticState(stamp, joint_index, values[:-2].copy(), float(values[-2]), float(values[-1]), labels)


def _three(values: Any, what: str) -> Any:
    if len(values) != 3:
        raise ProtocolError(f"{what} must have 3 components, got {len(values)}")
    return values


def _joint_index(name: str) -> int:
    prefix, _, number = name.partition("_")
    if prefix != "joint" or not number.isdigit() or int(number) < 1:
        raise ProtocolError(f"joint name {name!r} is not joint_<i> with i >= 1")
    return int(number)
