"""This process' end of the recording channel (:mod:`mrm_common.record_channel`), for MrmNode publishers.

When the launcher sets ``MRM_RECORD_CHANNEL`` (and ``MRM_RECORD_CHANNEL_TOPICS``), every
:class:`~mrm_common.ros.intra_process.CountingPublisher` of a listed topic also queues its CDR bytes
on the process' one :class:`~mrm_common.record_channel.ChannelWriter`, and the queue is flushed when
the outermost callback returns (:meth:`MrmNode.guard`; in a composed process
:meth:`~mrm_common.ros.intra_process.IntraProcess.exit`, after the drain): one send per cycle and process. Without
the variables (``ros2 run`` by hand, a Jazzy launch file, ``ros2 bag record``) nothing changes.

The writer connects at its first flush and retries while the recorder is not listening yet (what
is queued meanwhile goes out once it is); a recorder that never comes is reported at the end, and
the launcher's completeness check counts what it lost.
"""

from __future__ import annotations

import os
import sys
import time

from rclpy.serialization import serialize_message

from mrm_common.record_channel import ENV_CHANNEL, ENV_TOPICS, ChannelError, ChannelWriter, channel_topics

_writer: ChannelWriter | None = None
_opened = False
_topics: frozenset[str] = frozenset()


def writer() -> ChannelWriter | None:
    """The process' channel writer (opened on first use from the environment), or None."""
    global _writer, _opened, _topics
    if not _opened:
        _opened = True
        name = os.environ.get(ENV_CHANNEL, "")
        if name:
            _topics = channel_topics(os.environ.get(ENV_TOPICS))
            try:
                _writer = ChannelWriter(name)
            except ChannelError as exc:  # a malformed name: say so, record over DDS
                print(f"[mrm] {exc}; recording over DDS", file=sys.stderr, flush=True)
                _writer = None
    return _writer


class RecordTap:
    """What a publisher needs to put its messages on the channel."""

    __slots__ = ("writer", "topic_id")

    def __init__(self, w: ChannelWriter, topic_id: int) -> None:
        self.writer, self.topic_id = w, topic_id

    def add(self, msg) -> None:
        """Queue one message (CDR bytes as the hot path publishes them, or a message object)."""
        data = msg if type(msg) is bytes else (bytes(msg) if isinstance(msg, (bytearray, memoryview))
                                               else serialize_message(msg))
        self.writer.add(self.topic_id, time.time_ns(), data)


def tap_for(topic_name: str) -> RecordTap | None:
    """The tap of a publisher of ``topic_name`` (resolved), or None when the topic is not on the channel."""
    w = writer()
    if w is None or topic_name not in _topics:
        return None
    return RecordTap(w, w.topic_id(topic_name))


def flush() -> None:
    """Send what the process queued (non-blocking); a no-op without a channel."""
    if _writer is not None:
        _writer.flush()


def close(timeout_s: float = 2.0) -> None:
    """At the process' end: send the backlog (blocking up to ``timeout_s``) and close."""
    global _writer
    if _writer is not None:
        w, _writer = _writer, None
        if not w.close(timeout_s):
            print(f"[mrm] recording channel: backlog not delivered ({w.pending_bytes} bytes, "
                  f"{w.dropped} messages dropped{', ' + w.broken if w.broken else ''})", file=sys.stderr, flush=True)
