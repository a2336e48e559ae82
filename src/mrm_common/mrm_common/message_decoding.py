"""Decoding of the contract's messages (rosbags, Stores.ROS2_JAZZY), the other way of :mod:`mrm_common.messages`.

:func:`decode` returns the rosbags message object; the ``*_from_cdr`` helpers return the signal
dataclasses of :mod:`mrm_common.signals`. For the cycle's hot path (a node reading its inputs) see
:mod:`mrm_common.ros.wire`, which reads the fixed layouts without rosbags; for whole bags
:mod:`mrm_common.bag.columns`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mrm_common.bag import cdr
from mrm_common.bag.msgdefs import typestore
from mrm_common.errors import ProtocolError
from mrm_common.messages import FLOAT64_MULTI_ARRAY, JOINT_STATE, JOINT_TRAJECTORY, POINT_STAMPED, WRENCH_STAMPED
from mrm_common.signals import CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

__all__ = ["critic_from_cdr", "decode", "effort_command_from_cdr", "intention_from_cdr", "joint_state_from_cdr",
           "player_state_from_cdr", "stamp_ns", "typestore", "wrench_from_cdr"]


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


def _joint_index(name: str) -> int:
    prefix, _, number = name.partition("_")
    if prefix != "joint" or not number.isdigit() or int(number) < 1:
        raise ProtocolError(f"joint name {name!r} is not joint_<i> with i >= 1")
    return int(number)
