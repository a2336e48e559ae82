"""The live view's end of the recorder's relay (:mod:`mrm_common.channel_relay`), ROS-free."""

from __future__ import annotations

import os
import threading
from collections import deque

from mrm_common.channel_relay import ENV_VIEW_CHANNEL, ENV_VIEW_TOPICS, RELAY_SOCKET_BYTES
from mrm_common.record_channel import ChannelError, ChannelServer, channel_topics
from mrm_tools.view.display import PAIR_DEPTH, PAIRED


class RelayedSamples:
    """The newest samples of the topics the recorder relays to the view (:mod:`mrm_common.channel_relay`).

    The channel's reader thread puts, the poll thread takes: ``joint_states`` and ``wrench`` keep
    :data:`PAIR_DEPTH` samples (a pair of one cycle), every other topic its newest one."""

    def __init__(self, name: str, topics: frozenset[str]) -> None:
        self.topics = topics
        self.received = 0
        self._lock = threading.Lock()
        self._newest: dict[str, deque] = {}
        self._server = ChannelServer(name, self.put, socket_buffer_bytes=RELAY_SOCKET_BYTES)

    @classmethod
    def from_env(cls, logger) -> "RelayedSamples | None":
        """The relay's end when ``mrm launch --view`` set ``MRM_VIEW_CHANNEL`` (else None: DDS only)."""
        name, topics = os.environ.get(ENV_VIEW_CHANNEL, ""), channel_topics(os.environ.get(ENV_VIEW_TOPICS))
        if not name or not topics:
            return None
        try:
            return cls(name, topics)
        except ChannelError as exc:   # cannot listen: the view reads DDS instead
            logger.warning(f"{exc}; the view subscribes on DDS instead")
            return None

    def put(self, topic: str, _log_ns: int, data: bytes) -> None:
        with self._lock:
            q = self._newest.get(topic)
            if q is None:
                q = self._newest[topic] = deque(maxlen=PAIR_DEPTH if topic in PAIRED else 1)
            q.append(data)
            self.received += 1

    def take(self) -> dict[str, tuple[None, list[bytes]]]:
        """What arrived since the last take, per topic (message type left to the server)."""
        with self._lock:
            out = {t: (None, list(q)) for t, q in self._newest.items() if q}
            for q in self._newest.values():
                q.clear()
        return out

    def close(self) -> None:
        self._server.close(timeout_s=0.5)
