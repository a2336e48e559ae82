"""Fast CDR decoding of the contract messages the nodes read every cycle (ROS-free).

Nodes subscribe with ``raw=True`` and decode here: ≈5× cheaper than rclpy's message
conversion (see ``mrm bench``, section ``graph``). Encoding uses
:mod:`mrm_common.messages` (published as bytes). Each ``*_in`` function applies the
input hygiene and returns ``(sample, "")`` or ``(None, reason)`` with reason one of
``not_finite``, ``wrong_length``, ``wrong_joint`` (or wrong frame), ``malformed`` (bytes that
are not a well-formed message); the node counts the reason and drops the message.
"""

from __future__ import annotations

import functools
import math
import struct
from collections.abc import Sequence

import numpy as np

from mrm_common.messages import BASE_FRAME, intention_to_cdr, joint_names, joint_state_to_cdr, player_state_to_cdr
from mrm_common.ros.cdr_layout import FixedLayout
from mrm_common.signals import EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

MALFORMED, NOT_FINITE, WRONG_LENGTH, WRONG_JOINT = "malformed", "not_finite", "wrong_length", "wrong_joint"
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_F64x3 = struct.Struct("<3d")
_NS = 1_000_000_000
_DOUBLES: dict[int, struct.Struct] = {}
_isfinite = math.isfinite


class Malformed(Exception):
    """Bytes that do not decode as the expected message."""


class _Reader:
    """Sequential CDR_LE reader; alignment relative to the byte after the 4-byte encapsulation."""

    __slots__ = ("b", "o", "end")

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[0] != 0 or data[1] != 1:
            raise Malformed("not CDR little-endian")
        self.b, self.o, self.end = data, 4, len(data)

    def _need(self, n: int) -> None:
        if n < 0 or self.o + n > self.end:
            raise Malformed("truncated")

    def u32(self) -> int:
        self.o += -(self.o - 4) & 3
        self._need(4)
        v = _U32.unpack_from(self.b, self.o)[0]
        self.o += 4
        return v

    def time_ns(self) -> int:
        self.o += -(self.o - 4) & 3
        self._need(8)
        s, ns = _TIME.unpack_from(self.b, self.o)
        self.o += 8
        return s * _NS + ns

    def string(self) -> str:
        n = self.u32()
        self._need(n)
        if n == 0:
            raise Malformed("string without terminator")
        s = self.b[self.o:self.o + n - 1].decode("utf-8", "replace")
        self.o += n
        return s

    def strings(self) -> tuple[str, ...]:
        n = self.u32()
        self._need(4 * n)
        return tuple(self.string() for _ in range(n))

    def f64s(self) -> tuple[float, ...]:
        n = self.u32()
        if n == 0:
            return ()
        self.o += -(self.o - 4) & 7
        self._need(8 * n)
        packer = _DOUBLES.get(n)
        if packer is None:
            packer = _DOUBLES.setdefault(n, struct.Struct(f"<{n}d"))
        a = packer.unpack_from(self.b, self.o)
        self.o += 8 * n
        return a

    def f64x3(self) -> tuple[float, float, float]:
        self.o += -(self.o - 4) & 7
        self._need(24)
        v = _F64x3.unpack_from(self.b, self.o)
        self.o += 24
        return v


def _finite(*seqs: Sequence[float]) -> bool:
    for seq in seqs:
        for x in seq:
            if not _isfinite(x):
                return False
    return True


def decode_joint_state(data: bytes) -> tuple[int, str, tuple[str, ...], tuple, tuple, tuple]:
    """sensor_msgs/JointState → (stamp_ns, frame_id, names, position, velocity, effort)."""
    r = _Reader(data)
    return r.time_ns(), r.string(), r.strings(), r.f64s(), r.f64s(), r.f64s()


def decode_joint_trajectory(data: bytes):
    """trajectory_msgs/JointTrajectory → (stamp_ns, names, [(positions, velocities, accelerations, effort)])."""
    r = _Reader(data)
    stamp, _frame, names = r.time_ns(), r.string(), r.strings()
    n = r.u32()
    r._need(16 * n)
    points = []
    for _ in range(n):
        points.append((r.f64s(), r.f64s(), r.f64s(), r.f64s()))
        r.time_ns()
    return stamp, names, points


def decode_wrench_stamped(data: bytes) -> tuple[int, str, tuple[float, float, float], tuple[float, float, float]]:
    """geometry_msgs/WrenchStamped → (stamp_ns, frame_id, force, torque)."""
    r = _Reader(data)
    return r.time_ns(), r.string(), r.f64x3(), r.f64x3()


_last_joint_state: list = [None, 0, (None, MALFORMED)]


def joint_state_in(data: bytes, n: int) -> tuple[JointStateSample | None, str]:
    """``joint_states`` of an n-joint robot (names ``joint_1..n`` in order, n values each, finite).

    As the bridges publish it (contract names, empty frame_id): read through a
    :class:`~mrm_common.ros.cdr_layout.FixedLayout`; anything else through the full decoder. The
    same ``bytes`` object decoded again (the readers of one composed process share one take)
    returns the same sample; its arrays are read-only for that reason."""
    last = _last_joint_state
    if data is last[0] and n == last[1]:
        return last[2]
    out = _joint_state_in(data, n)
    if out[0] is not None:
        for a in (out[0].position, out[0].velocity, out[0].effort):
            a.flags.writeable = False
    last[0], last[1], last[2] = data, n, out
    return out


def _joint_state_in(data: bytes, n: int) -> tuple[JointStateSample | None, str]:
    x = _joint_state_layout(n).doubles(data)
    if x is not None:
        q, v, e = x[:n], x[n:2 * n], x[2 * n:]
        stamp = FixedLayout.stamp_ns(data)
    else:
        try:
            stamp, _f, names, q, v, e = decode_joint_state(data)
        except Malformed:
            return None, MALFORMED
        if names != joint_names(n):
            return None, WRONG_LENGTH if len(names) != n else WRONG_JOINT
    if not (len(q) == len(v) == len(e) == n):
        return None, WRONG_LENGTH
    if not _finite(q, v, e):
        return None, NOT_FINITE
    return JointStateSample(stamp, np.array(q), np.array(v), np.array(e)), ""


def wrench_in(data: bytes) -> tuple[WrenchSample | None, str]:
    """``wrench`` in base_link (another frame: ``wrong_joint``), finite force."""
    try:
        stamp, frame, force, _torque = decode_wrench_stamped(data)
    except Malformed:
        return None, MALFORMED
    if frame != BASE_FRAME:
        return None, WRONG_JOINT
    if not _finite(force):
        return None, NOT_FINITE
    return WrenchSample(stamp, np.array(force)), ""


@functools.cache
def _joint_state_layout(n: int) -> FixedLayout:
    def encode(x):
        return joint_state_to_cdr(JointStateSample(0, np.array(x[:n]), np.array(x[n:2 * n]), np.array(x[2 * n:])))
    return FixedLayout(encode, 3 * n)


@functools.cache
def _intention_layout(n: int) -> FixedLayout:
    def encode(x):
        return intention_to_cdr(IntentionSample(0, np.array(x[:n]), np.array(x[n:2 * n]), np.array(x[2 * n:]),
                                                np.zeros(3)))
    return FixedLayout(encode, 3 * n)


@functools.cache
def _player_state_layout(j: int) -> FixedLayout:
    return FixedLayout(lambda x: player_state_to_cdr(PlayerState(0, j, *x)), 4)


def intention_in(data: bytes, n: int) -> tuple[IntentionSample | None, str]:
    """``intention``: one point, n positions/velocities/accelerations, finite.

    As the estimator publishes it (contract names, empty frame_id): read through a
    :class:`~mrm_common.ros.cdr_layout.FixedLayout`; anything else through the full decoder."""
    x = _intention_layout(n).doubles(data)
    if x is not None:
        if not _finite(x):
            return None, NOT_FINITE
        return IntentionSample(FixedLayout.stamp_ns(data), np.array(x[:n]), np.array(x[n:2 * n]),
                               np.array(x[2 * n:]), np.full(3, np.nan)), ""
    return _intention_decoded(data, n)


def _intention_decoded(data: bytes, n: int) -> tuple[IntentionSample | None, str]:
    try:
        stamp, names, points = decode_joint_trajectory(data)
    except Malformed:
        return None, MALFORMED
    if names != joint_names(n):
        return None, WRONG_LENGTH if len(names) != n else WRONG_JOINT
    if len(points) != 1:
        return None, MALFORMED
    q, v, a, _e = points[0]
    if not (len(q) == len(v) == len(a) == n):
        return None, WRONG_LENGTH
    if not _finite(q, v, a):
        return None, NOT_FINITE
    return IntentionSample(stamp, np.array(q), np.array(v), np.array(a), np.full(3, np.nan)), ""


def player_state_in(data: bytes, joint_index: int) -> tuple[PlayerState | None, str]:
    """``joint_<j>/player_state``: joint j only, one point, one finite value per field (the
    players' own encoding through a :class:`~mrm_common.ros.cdr_layout.FixedLayout`)."""
    x = _player_state_layout(joint_index).doubles(data)
    if x is not None:
        if not _finite(x):
            return None, NOT_FINITE
        return PlayerState(FixedLayout.stamp_ns(data), joint_index, *x), ""
    return _player_state_decoded(data, joint_index)


def _player_state_decoded(data: bytes, joint_index: int) -> tuple[PlayerState | None, str]:
    try:
        stamp, names, points = decode_joint_trajectory(data)
    except Malformed:
        return None, MALFORMED
    if names != (f"joint_{joint_index}",):
        return None, WRONG_LENGTH if len(names) != 1 else WRONG_JOINT
    if len(points) != 1:
        return None, MALFORMED
    fields = points[0]
    if any(len(f) != 1 for f in fields):
        return None, WRONG_LENGTH
    vals = [float(f[0]) for f in fields]
    if not _finite(vals):
        return None, NOT_FINITE
    return PlayerState(stamp, joint_index, *vals), ""


def command_credential(data: bytes) -> str:
    """The ``header.frame_id`` of an ``effort_command`` (its credential, :mod:`mrm_common.command_authority`);
    ``""`` when the bytes do not decode."""
    try:
        r = _Reader(data)
        r.time_ns()
        return r.string()
    except Malformed:
        return ""


def effort_command_in(data: bytes, joint_index: int) -> tuple[EffortCommand | None, str]:
    """``joint_<i>/effort_command``: joint i only, one finite effort."""
    try:
        stamp, _f, names, _q, _v, e = decode_joint_state(data)
    except Malformed:
        return None, MALFORMED
    if names != (f"joint_{joint_index}",):
        return None, WRONG_LENGTH if len(names) != 1 else WRONG_JOINT
    if len(e) != 1:
        return None, WRONG_LENGTH
    x = e[0]
    if not _isfinite(x):
        return None, NOT_FINITE
    return EffortCommand(stamp, joint_index, x), ""
