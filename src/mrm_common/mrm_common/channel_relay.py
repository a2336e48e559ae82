"""The recorder's copy of the cycle messages for the live view, ROS-free: a lossy relay channel.

Why: a live view that subscribes to the cycle topics on DDS costs the loop. Every matched reader
adds a DDS write per message in the loop's processes (the recording channel had let them skip the
write while only the recorder listened, :mod:`mrm_common.record_channel`), and the view's own DDS
threads wake ≈ 8 000 times a second at 1 kHz. Measured on 2 cores with a CPU hog and an observer
(`mrm launch nominal`, 15 s, three runs each, session 10): without a view the emulation ran at
0.85-0.99 × real time; with the view on DDS at 0.82-0.92 (niced: 6-28 Hz shown) or 0.71-0.83
(SCHED_FIFO 1: 49-59 Hz shown). The recorder already receives every cycle message over the
recording channel, off the loop's path: it hands a copy of the view's topics to the view process
over a second stream of the same wire format (:class:`ChannelRelay`), and the view reads it with
the channel's own server (:class:`~mrm_common.record_channel.ChannelServer`).

The relay must never hold the recorder back or show the person an old picture: its kernel buffer
is small (:data:`RELAY_SOCKET_BYTES`) and it keeps no backlog worth speaking of
(:data:`RELAY_PENDING_BYTES`); what the view does not take in time is dropped and counted
(``dropped``), whole messages only. A view that is not there yet, or went away, is looked for
again every :data:`RECONNECT_S`.
"""

from __future__ import annotations

import os
import threading
import time

from mrm_common.record_channel import ChannelWriter, channel_topics
from mrm_common.stamp_window import StampWindow, header_stamp

ENV_VIEW_CHANNEL = "MRM_VIEW_CHANNEL"
"""Environment variable: the live view's abstract socket name (unset: no relay)."""
ENV_VIEW_TOPICS = "MRM_VIEW_CHANNEL_TOPICS"
"""Environment variable: comma-separated topic names (resolved) the relay forwards."""

RELAY_SOCKET_BYTES = 64 << 10
"""Kernel buffer of the relay's stream [bytes]: ≈ 40 ms of a 1 kHz planar graph's view topics."""
RELAY_PENDING_BYTES = 32 << 10
"""User-space backlog the relay keeps while the view is behind [bytes] (beyond: dropped, counted)."""
RECONNECT_S = 1.0
"""How often a relay without a view tries to reach one [s]."""
FLUSH_PERIOD_S = 0.002
"""The relay sends what it queued at most this often [s] (one send per a few cycles, not per message)."""
WINDOW_S = 1.0 / 120.0
"""The relay forwards the first message of each topic per window of this length [s] (twice the view's
default display rate: the view, which shows the newest sample per display period, loses nothing it
would show, and takes ≈ 8× fewer messages at 1 kHz). By header stamp where the message has one, so
that ``joint_states`` and ``wrench`` of one cycle pass together; else by log time."""


class ChannelRelay:
    """Forwards ``(topic, log_time_ns, cdr)`` of the named topics to a view's channel, lossy.

    Thread-safe: the recorder calls :meth:`forward` from its channel reader threads.

    Args:
        name: the view's abstract socket name.
        topics: resolved topic names to forward (others are ignored).
        stamped: those of them whose messages carry a header stamp (windowed by it).
        window_s: one message per topic and window [s] (0: every message).
    """

    def __init__(self, name: str, topics: frozenset[str], stamped: frozenset[str] = frozenset(),
                 window_s: float = WINDOW_S) -> None:
        if not name:
            raise ValueError("a relay needs the view channel's name")
        self.name = name
        self.topics = topics
        self.stamped = stamped
        """Topics whose messages start with a std_msgs/Header: windowed by that stamp."""
        self._window = StampWindow(int(round(window_s * 1e9)))
        self.forwarded = 0
        self.dropped = 0
        self.connections = 0
        self._lock = threading.Lock()
        self._writer = self._new_writer()
        self._last_flush = 0.0
        self._broken_at: float | None = None

    def _new_writer(self) -> ChannelWriter:
        # connect_timeout_s 0: one try per RECONNECT_S, handled here (the view may come late or never)
        return ChannelWriter(self.name, max_pending_bytes=RELAY_PENDING_BYTES, connect_timeout_s=0.0,
                             retry_s=RECONNECT_S, socket_buffer_bytes=RELAY_SOCKET_BYTES)

    def forward(self, topic: str, log_time_ns: int, cdr: bytes) -> None:
        """Queue one message if it is a view topic; send at most every :data:`FLUSH_PERIOD_S`."""
        if topic not in self.topics:
            return
        stamp = header_stamp(cdr) if topic in self.stamped else None
        if not self._window.passes(topic, log_time_ns if stamp is None else stamp):
            return
        with self._lock:
            w = self._writer
            if w.broken is not None:   # no view listening (yet), or it went away: look again later
                now = time.monotonic()
                if self._broken_at is None:
                    self._broken_at = now
                if now - self._broken_at < RECONNECT_S:
                    self.dropped += 1
                    return
                w.close(timeout_s=0.0)
                w = self._writer = self._new_writer()
                self._broken_at = None
            was_connected = w.connected
            before = w.dropped
            w.add(w.topic_id(topic), log_time_ns, cdr)
            self.forwarded += 1 - (w.dropped - before)
            self.dropped += w.dropped - before
            now = time.monotonic()
            if now - self._last_flush >= FLUSH_PERIOD_S:
                self._last_flush = now
                w.flush()
                if w.connected and not was_connected:
                    self.connections += 1

    def close(self) -> None:
        with self._lock:
            self._writer.close(timeout_s=0.0)


def relay_from_env(stamped: frozenset[str] = frozenset()) -> ChannelRelay | None:
    """The relay the launcher asked for (``MRM_VIEW_CHANNEL`` and ``MRM_VIEW_CHANNEL_TOPICS``), or None;
    ``stamped``: the topics whose messages carry a header (:data:`mrm_common.messages.HEADER_TYPES`)."""
    name = os.environ.get(ENV_VIEW_CHANNEL, "")
    topics = channel_topics(os.environ.get(ENV_VIEW_TOPICS))
    if not name or not topics:
        return None
    return ChannelRelay(name, topics, stamped & topics)
