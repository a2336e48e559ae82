"""Per-topic decimation by time window, and the header stamp of stamped CDR messages (ROS-free).

One concept used twice: the live view's display rate (:class:`mrm_tools.view.display.DisplayRate`)
and the recorder's relay to the view (:class:`mrm_common.channel_relay.ChannelRelay`) both pass the
first message of each topic per window of time — by header stamp where the message has one, so a
cycle's ``joint_states`` and ``wrench`` pass together.
"""

from __future__ import annotations

_STAMPED_OFFSET = 4   # a header stamp follows the 4-byte CDR encapsulation


def header_stamp(data: bytes) -> int | None:
    """The header stamp [ns] of a CDR message that starts with a std_msgs/Header (None if too short)."""
    if len(data) < _STAMPED_OFFSET + 8:
        return None
    sec = int.from_bytes(data[4:8], "little", signed=True)
    nsec = int.from_bytes(data[8:12], "little")
    return sec * 1_000_000_000 + nsec


class StampWindow:
    """Passes the first message of each topic per window of ``window_ns`` (0: every message)."""

    def __init__(self, window_ns: int) -> None:
        if not window_ns >= 0:
            raise ValueError(f"window must be >= 0 ns, got {window_ns}")
        self.window_ns = int(window_ns)
        self._last: dict[str, int] = {}

    def passes(self, topic: str, time_ns: int) -> bool:
        """True if ``topic``'s message at ``time_ns`` (its stamp or log time) is the first of its window."""
        if self.window_ns == 0:
            return True
        w = int(time_ns) // self.window_ns
        if self._last.get(topic) == w:
            return False
        self._last[topic] = w
        return True

    def reset(self) -> None:
        """Forget the windows seen (after a seek)."""
        self._last.clear()
