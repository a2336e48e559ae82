"""``mrm view BAG``: a bag played into the :class:`~mrm_tools.view.server.ViewServer` with play/pause/seek.

The bag's messages are decimated to the display rate once, on load (the 1 kHz topics shrink
to the display rate; latched topics and diagnostics are kept whole), then played at the
recorded pace × speed. The Foxglove app's playback bar sends play / pause / speed / seek
(``Capability.PlaybackControl``); the server answers with the playback state. ROS-free.
"""

from __future__ import annotations

import bisect
import threading
import time
from pathlib import Path

from foxglove.websocket import PlaybackCommand, PlaybackState, PlaybackStatus

from mrm_common import topics as T
from mrm_common.bag.reader import iter_raw
from mrm_common.errors import BagError
from mrm_tools.view.display import DisplayRate, header_stamp
from mrm_tools.view.server import DEFAULT_PORT, DEFAULT_RATE_HZ, ViewServer, _has_header


class BagPlayer:
    """Plays one bag (directory or .mcap) into a view server.

    Args:
        bag: the bag.
        host, port, rate_hz: as :class:`ViewServer`.
        speed: playback speed (× recorded pace).
        start_playing: start at once (else paused at the beginning).
        loop: start again at the end.
    """

    def __init__(self, bag: Path | str, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 rate_hz: float = DEFAULT_RATE_HZ, speed: float = 1.0, start_playing: bool = True,
                 loop: bool = False) -> None:
        self.items = self._load(Path(bag), rate_hz)
        if not self.items:
            raise BagError(f"{bag}: no messages to show")
        self.times = [t for t, *_ in self.items]
        self.start_ns, self.end_ns = self.times[0], self.times[-1]
        self.speed = float(speed)
        self.loop = loop
        self.playing = start_playing
        self.index = 0
        self.position_ns = self.start_ns
        self._lock = threading.Condition()
        self._seek_to: int | None = None
        self.server = ViewServer(host, port, rate_hz=0.0, playback_range_ns=(self.start_ns, self.end_ns),
                                 listener=self)
        self.stopped = False

    @staticmethod
    def _load(bag: Path, rate_hz: float) -> list[tuple[int, str, str, bytes]]:
        """(time, topic, type, bytes) sorted by time: header stamp where there is one, else log time."""
        rate = DisplayRate(rate_hz)
        out = []
        first_desc = []
        for m in iter_raw(bag):
            if m.topic == T.CLOCK.name:
                continue
            t = header_stamp(m.data) if _has_header(m.msgtype) else m.log_time_ns
            if t is None:
                continue
            if m.topic == T.ROBOT_DESCRIPTION.name or m.topic == T.RUN_INFO.name:
                first_desc.append((m.topic, m.msgtype, m.data))
                continue
            if rate.passes(m.topic, t):
                out.append((t, m.topic, m.msgtype, m.data))
        out.sort(key=lambda x: x[0])
        t0 = out[0][0] if out else 0
        return [(t0, topic, msgtype, data) for topic, msgtype, data in first_desc] + out

    # ---------------------------------------------------------------- playback control (server thread)
    def on_playback_control_request(self, request) -> PlaybackState:
        with self._lock:
            self.playing = request.playback_command == PlaybackCommand.Play
            if request.playback_speed and request.playback_speed > 0:
                self.speed = float(request.playback_speed)
            if request.seek_time is not None:
                self._seek_to = int(request.seek_time)
            self._lock.notify_all()
            return self.state(request.request_id, did_seek=request.seek_time is not None)

    def state(self, request_id: str | None = None, did_seek: bool = False) -> PlaybackState:
        status = (PlaybackStatus.Ended if self.index >= len(self.items)
                  else PlaybackStatus.Playing if self.playing else PlaybackStatus.Paused)
        return PlaybackState(status=status, current_time=int(self.position_ns), playback_speed=self.speed,
                             did_seek=did_seek, request_id=request_id)

    def seek(self, time_ns: int) -> None:
        """Jump to ``time_ns`` (bag time): the robot and run info are sent again, then play on from there."""
        self.index = bisect.bisect_left(self.times, time_ns)
        self.position_ns = max(self.start_ns, min(int(time_ns), self.end_ns))
        self.server.reset()
        self.server.replay_latched()

    # ---------------------------------------------------------------- the player loop
    def run(self, until: float | None = None) -> None:
        """Play until stopped (``until``: wall-clock seconds at most, for tests)."""
        t_stop = None if until is None else time.monotonic() + until
        wall0, bag0 = time.monotonic(), self.position_ns
        while not self.stopped and (t_stop is None or time.monotonic() < t_stop):
            with self._lock:
                if self._seek_to is not None:
                    self.seek(self._seek_to)
                    self._seek_to = None
                    wall0, bag0 = time.monotonic(), self.position_ns
                self.server.resend_pending()
                if not self.playing or self.index >= len(self.items):
                    if self.index >= len(self.items) and self.loop:
                        self.seek(self.start_ns)
                        wall0, bag0 = time.monotonic(), self.position_ns
                        continue
                    self._lock.wait(0.05)
                    wall0, bag0 = time.monotonic(), self.position_ns
                    continue
                now_bag = bag0 + int((time.monotonic() - wall0) * 1e9 * self.speed)
                before = self.index
                while self.index < len(self.items) and self.times[self.index] <= now_bag:
                    t, topic, msgtype, data = self.items[self.index]
                    self.server.feed(topic, t, data, msgtype)
                    self.index += 1
                self.position_ns = min(now_bag, self.end_ns)
                if self.index >= len(self.items) > before:
                    self.server.server.broadcast_playback_state(self.state())
            time.sleep(0.005)

    def stop(self) -> None:
        self.stopped = True
        self.server.stop()
