"""ROS messages ↔ :mod:`mrm_common.signals`, with input hygiene.

Every ``*_in`` function returns ``(sample, "")`` or ``(None, reason)`` with reason one of
``not_finite``, ``wrong_length``, ``wrong_joint`` (or wrong frame), ``malformed``; the
node counts the reason and drops the message, never acts on it. Stale stamps are checked
by :class:`StampGate` (the node knows which cycle is current).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from mrm_common.messages import BASE_FRAME, critic_layout, joint_names
from mrm_common.signals import (
    CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample,
)

NS = 1_000_000_000
NOT_FINITE, WRONG_LENGTH, WRONG_JOINT, MALFORMED, STALE = "not_finite", "wrong_length", "wrong_joint", "malformed", "stale"


def to_time(stamp_ns: int) -> Time:
    """Integer nanoseconds → builtin_interfaces/Time."""
    return Time(sec=int(stamp_ns // NS), nanosec=int(stamp_ns % NS))


def stamp_of(msg) -> int:
    """Header stamp → integer nanoseconds."""
    s = msg.header.stamp
    return int(s.sec) * NS + int(s.nanosec)


def _finite(*arrays) -> bool:
    return all(bool(np.all(np.isfinite(a))) for a in arrays)


# ------------------------------------------------------------------ outbound
def joint_state_msg(sample: JointStateSample, names: Sequence[str]) -> JointState:
    """``joint_states``: q [rad], q̇ [rad/s], effort = τ_s [N·m]."""
    msg = JointState()
    msg.header.stamp = to_time(sample.stamp_ns)
    msg.name = list(names)
    msg.position = np.asarray(sample.position, dtype=float).tolist()
    msg.velocity = np.asarray(sample.velocity, dtype=float).tolist()
    msg.effort = np.asarray(sample.effort, dtype=float).tolist()
    return msg


def wrench_msg(sample: WrenchSample) -> WrenchStamped:
    """``wrench``: human force [N] in base_link, torque zero."""
    msg = WrenchStamped()
    msg.header.stamp = to_time(sample.stamp_ns)
    msg.header.frame_id = BASE_FRAME
    f = sample.force
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = float(f[0]), float(f[1]), float(f[2])
    return msg


def point_msg(stamp_ns: int, xyz) -> PointStamped:
    """PointStamped [m] in base_link (``intention_cartesian``, ``human/intention_true``)."""
    msg = PointStamped()
    msg.header.stamp = to_time(stamp_ns)
    msg.header.frame_id = BASE_FRAME
    msg.point.x, msg.point.y, msg.point.z = float(xyz[0]), float(xyz[1]), float(xyz[2])
    return msg


def intention_msg(sample: IntentionSample, names: Sequence[str]) -> JointTrajectory:
    """``intention``: one point with q̂, q̂̇, q̂̈."""
    msg = JointTrajectory()
    msg.header.stamp = to_time(sample.stamp_ns)
    msg.joint_names = list(names)
    pt = JointTrajectoryPoint()
    pt.positions = np.asarray(sample.position, dtype=float).tolist()
    pt.velocities = np.asarray(sample.velocity, dtype=float).tolist()
    pt.accelerations = np.asarray(sample.acceleration, dtype=float).tolist()
    msg.points = [pt]
    return msg


def player_state_msg(state: PlayerState) -> JointTrajectory:
    """``joint_<i>/player_state``: q_i, q̇_i, q̈_i, effort = û_i2."""
    msg = JointTrajectory()
    msg.header.stamp = to_time(state.stamp_ns)
    msg.joint_names = [f"joint_{state.joint_index}"]
    pt = JointTrajectoryPoint()
    pt.positions, pt.velocities = [float(state.position)], [float(state.velocity)]
    pt.accelerations, pt.effort = [float(state.acceleration)], [float(state.u2)]
    msg.points = [pt]
    return msg


def effort_command_msg(cmd: EffortCommand) -> JointState:
    """``joint_<i>/effort_command``: effort = γ_i·u_i [N·m], position/velocity empty."""
    msg = JointState()
    msg.header.stamp = to_time(cmd.stamp_ns)
    msg.name = [f"joint_{cmd.joint_index}"]
    msg.effort = [float(cmd.effort)]
    return msg


def critic_msg(critic: CriticState) -> Float64MultiArray:
    """``joint_<i>/critic``: data = [Ŵ_ic…, Ĵ_i, e_ic], labelled blocks (as :mod:`mrm_common.messages`)."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=lab, size=size, stride=stride)
                      for lab, size, stride in critic_layout(critic)]
    msg.data = np.concatenate([np.asarray(critic.weights, dtype=float).ravel(),
                               [float(critic.cost), float(critic.residual)]]).tolist()
    return msg


def clock_msg(stamp_ns: int) -> Clock:
    """``/clock`` (lockstep)."""
    return Clock(clock=to_time(stamp_ns))


# ------------------------------------------------------------------ inbound
def joint_state_in(msg: JointState, n: int) -> tuple[JointStateSample | None, str]:
    """``joint_states`` of an n-joint robot; names must be ``joint_1..n`` in order."""
    if tuple(msg.name) != joint_names(n):
        return None, WRONG_LENGTH if len(msg.name) != n else WRONG_JOINT
    if not (len(msg.position) == len(msg.velocity) == len(msg.effort) == n):
        return None, WRONG_LENGTH
    q, v, e = (np.array(x, dtype=float) for x in (msg.position, msg.velocity, msg.effort))
    if not _finite(q, v, e):
        return None, NOT_FINITE
    return JointStateSample(stamp_of(msg), q, v, e), ""


def wrench_in(msg: WrenchStamped) -> tuple[WrenchSample | None, str]:
    """``wrench`` in base_link (another frame counts as ``wrong_joint``)."""
    if msg.header.frame_id != BASE_FRAME:
        return None, WRONG_JOINT
    f = msg.wrench.force
    force = np.array([f.x, f.y, f.z], dtype=float)
    if not np.all(np.isfinite(force)):
        return None, NOT_FINITE
    return WrenchSample(stamp_of(msg), force), ""


def intention_in(msg: JointTrajectory, n: int) -> tuple[IntentionSample | None, str]:
    """``intention``: one point with n positions, velocities, accelerations."""
    if tuple(msg.joint_names) != joint_names(n):
        return None, WRONG_LENGTH if len(msg.joint_names) != n else WRONG_JOINT
    if len(msg.points) != 1:
        return None, MALFORMED
    pt = msg.points[0]
    if not (len(pt.positions) == len(pt.velocities) == len(pt.accelerations) == n):
        return None, WRONG_LENGTH
    q, v, a = (np.array(x, dtype=float) for x in (pt.positions, pt.velocities, pt.accelerations))
    if not _finite(q, v, a):
        return None, NOT_FINITE
    return IntentionSample(stamp_of(msg), q, v, a, np.full(3, np.nan)), ""


def player_state_in(msg: JointTrajectory, joint_index: int) -> tuple[PlayerState | None, str]:
    """``joint_<j>/player_state`` of joint j: one joint, one point, one value per field."""
    if list(msg.joint_names) != [f"joint_{joint_index}"]:
        return None, WRONG_LENGTH if len(msg.joint_names) != 1 else WRONG_JOINT
    if len(msg.points) != 1:
        return None, MALFORMED
    pt = msg.points[0]
    fields = (pt.positions, pt.velocities, pt.accelerations, pt.effort)
    if any(len(f) != 1 for f in fields):
        return None, WRONG_LENGTH
    vals = [float(f[0]) for f in fields]
    if not all(math.isfinite(x) for x in vals):
        return None, NOT_FINITE
    return PlayerState(stamp_of(msg), joint_index, *vals), ""


def effort_command_in(msg: JointState, joint_index: int) -> tuple[EffortCommand | None, str]:
    """``joint_<i>/effort_command`` of joint i: one name, one effort."""
    if list(msg.name) != [f"joint_{joint_index}"]:
        return None, WRONG_LENGTH if len(msg.name) != 1 else WRONG_JOINT
    if len(msg.effort) != 1:
        return None, WRONG_LENGTH
    e = float(msg.effort[0])
    if not math.isfinite(e):
        return None, NOT_FINITE
    return EffortCommand(stamp_of(msg), joint_index, e), ""


class StampGate:
    """Per-stream stale-stamp check: a stamp must be newer than the last accepted one and,
    when a reference is known, within ``window_ns`` of it (not older, not further ahead)."""

    def __init__(self, window_ns: int | None = None) -> None:
        self.last_ns: int | None = None
        self.window_ns = window_ns

    def admit(self, stamp_ns: int, reference_ns: int | None = None) -> bool:
        if self.last_ns is not None and stamp_ns <= self.last_ns:
            return False
        if reference_ns is not None and self.window_ns is not None and abs(stamp_ns - reference_ns) > self.window_ns:
            return False
        self.last_ns = stamp_ns
        return True
