"""Reading CDR_LE bytes of the contract's messages field by field (ROS-free; :mod:`mrm_common.bag.cdr` writes them).

A sequential reader with CDR's alignment and the full decoders of the messages the graph reads every
cycle: the structural half of :mod:`mrm_common.ros.wire` (which adds the input hygiene), and the walk of
:mod:`mrm_common.bag.columns` (which records where the fields lie). A message that is not well-formed
raises :class:`Malformed`.
"""

from __future__ import annotations

import struct

_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_F64x3 = struct.Struct("<3d")
_NS = 1_000_000_000
_DOUBLES: dict[int, struct.Struct] = {}


class Malformed(Exception):
    """Bytes that do not decode as the expected message."""


class CdrReader:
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


def decode_joint_state(data: bytes) -> tuple[int, str, tuple[str, ...], tuple, tuple, tuple]:
    """sensor_msgs/JointState → (stamp_ns, frame_id, names, position, velocity, effort)."""
    r = CdrReader(data)
    return r.time_ns(), r.string(), r.strings(), r.f64s(), r.f64s(), r.f64s()


def decode_joint_trajectory(data: bytes):
    """trajectory_msgs/JointTrajectory → (stamp_ns, names, [(positions, velocities, accelerations, effort)])."""
    r = CdrReader(data)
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
    r = CdrReader(data)
    return r.time_ns(), r.string(), r.f64x3(), r.f64x3()
