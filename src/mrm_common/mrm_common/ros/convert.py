"""ROS time and stamps for tools that hold rclpy message objects (tests, probes, operators), and the
drop reasons of the input hygiene.

The cycle's messages are encoded by :mod:`mrm_common.messages` and decoded by
:mod:`mrm_common.ros.wire` (raw CDR: no message objects on the cycle's path); the message-object
codec that used to live here had no user left once can_bridge and the module emulator moved to
them (session 10). Stale stamps are checked by the nodes (they know which cycle is current) and
dropped with :data:`STALE`.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time

from mrm_common.ros.wire import MALFORMED, NOT_FINITE, WRONG_JOINT, WRONG_LENGTH

NS = 1_000_000_000
STALE = "stale"
__all__ = ["MALFORMED", "NOT_FINITE", "NS", "STALE", "WRONG_JOINT", "WRONG_LENGTH", "stamp_of", "to_time"]


def to_time(stamp_ns: int) -> Time:
    """Integer nanoseconds → builtin_interfaces/Time."""
    return Time(sec=int(stamp_ns // NS), nanosec=int(stamp_ns % NS))


def stamp_of(msg) -> int:
    """Header stamp → integer nanoseconds."""
    s = msg.header.stamp
    return int(s.sec) * NS + int(s.nanosec)
