"""The recording channel: the graph's cycle messages to the recorder process without DDS, ROS-free.

Why: on the 2-core machines mrm targets, rclpy costs ≈ 30 µs of CPU to publish one message and
≈ 45 µs to take one (EventsExecutor, raw CDR, Fast DDS; measured, docs/benchmarks.md). A 1 kHz
planar cycle publishes 12 messages, so recording them over DDS alone (publish + take) cost more
than the 1 ms period — the recorder lost messages and the cycle its deadline. rosbag2 solves the
same problem with a recorder composed into the publishers' process (rclcpp intra-process); mrm
keeps its recorder in its own process (it must survive a crashing graph and finalise the bag) and
hands it the CDR bytes the publishers produce anyway, in batches, over one local stream socket per
process. A publisher then writes to DDS only while DDS has a subscriber of its own (an observer,
``ros2 topic echo``, ``ros2 bag record``), as :class:`~mrm_common.ros.intra_process.CountingPublisher`
already does.

Wire format (little endian), one stream per publishing process:

* announce: ``u32 len | u16 0xFFFF | u16 topic_id | topic name (UTF-8, len − 4 bytes)``
* message:  ``u32 len | u16 topic_id | i64 log_time_ns | CDR (len − 10 bytes)``

(``len`` counts the bytes after itself.)

The socket is a Linux abstract-namespace Unix socket (no file; local to the network namespace);
the recorder accepts only peers of its own user (``SO_PEERCRED``). The launcher chooses the name
and tells every process (``MRM_RECORD_CHANNEL``) and which topics go this way
(``MRM_RECORD_CHANNEL_TOPICS``, the graph description's cycle topics).

The writer never blocks the control cycle: :meth:`ChannelWriter.flush` sends what the socket
takes and keeps the rest (up to ``max_pending_bytes``, tens of seconds of a 1 kHz graph; beyond
it messages are dropped and counted: the launcher's completeness check then reports them lost).
"""

from __future__ import annotations

import os
import socket
import struct
import threading
import time
from collections.abc import Callable, Iterable

from mrm_common.errors import MrmError

ENV_CHANNEL = "MRM_RECORD_CHANNEL"
"""Environment variable: the recording channel's abstract socket name (unset: no channel)."""
ENV_TOPICS = "MRM_RECORD_CHANNEL_TOPICS"
"""Environment variable: comma-separated topic names (resolved) that go over the channel."""

ANNOUNCE = 0xFFFF
_LEN = struct.Struct("<I")
_MSG = struct.Struct("<IHq")
_ANN = struct.Struct("<IHH")
SOCKET_BUFFER_BYTES = 4 << 20
"""Kernel buffer asked for on both ends [bytes]: ≈ 3 s of a 1 kHz planar graph's messages."""
MAX_PENDING_BYTES = 64 << 20
"""User-space backlog a writer keeps while the recorder is behind [bytes] (beyond: dropped, counted)."""


class ChannelError(MrmError):
    """The recording channel cannot be opened or carries a malformed frame."""


def _address(name: str) -> str:
    if not name or "\0" in name:
        raise ChannelError(f"bad recording channel name {name!r}")
    return "\0" + name


def announce_frame(topic_id: int, topic: str) -> bytes:
    """The frame that names ``topic_id`` on a stream."""
    raw = topic.encode()
    return _ANN.pack(len(raw) + 4, ANNOUNCE, topic_id) + raw


def message_header(topic_id: int, log_time_ns: int, cdr_len: int) -> bytes:
    """The header of a message frame; its ``cdr_len`` bytes of CDR follow."""
    return _MSG.pack(cdr_len + 10, topic_id, log_time_ns)


def channel_topics(value: str | None) -> frozenset[str]:
    """Parse ``MRM_RECORD_CHANNEL_TOPICS`` (empty → none)."""
    return frozenset(t for t in (value or "").split(",") if t)


class ChannelWriter:
    """One process' end: announce topics, queue messages, flush without blocking.

    The connection is made at the first :meth:`flush` and retried every ``retry_s`` while the
    recorder is not listening yet (what is queued meanwhile is sent once it is); after
    ``connect_timeout_s`` without a recorder the writer gives up (``broken``) and drops.

    Args:
        name: the abstract socket name (``MRM_RECORD_CHANNEL``).
        max_pending_bytes: backlog kept while the recorder does not keep up [bytes].
        connect_timeout_s, retry_s: how long and how often to try to reach the recorder [s].
        socket_buffer_bytes: kernel send buffer asked for [bytes].
    """

    def __init__(self, name: str, max_pending_bytes: int = MAX_PENDING_BYTES, connect_timeout_s: float = 60.0,
                 retry_s: float = 0.1, socket_buffer_bytes: int = SOCKET_BUFFER_BYTES) -> None:
        self.name = name
        self.socket_buffer_bytes = socket_buffer_bytes
        self._addr = _address(name)
        self.max_pending_bytes = max_pending_bytes
        self.connect_timeout_s, self.retry_s = connect_timeout_s, retry_s
        self._sock: socket.socket | None = None
        self._first_try: float | None = None
        self._last_try: float | None = None
        self._ids: dict[str, int] = {}
        self._buf = bytearray()
        self._lock = threading.Lock()
        self.sent_messages = 0
        self.dropped = 0
        self.broken: str | None = None

    @property
    def connected(self) -> bool:
        return self._sock is not None

    def _connect(self) -> bool:
        now = time.monotonic()
        if self._last_try is not None and now - self._last_try < self.retry_s:
            return False
        first = self._first_try = now if self._first_try is None else self._first_try
        self._last_try = now
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, self.socket_buffer_bytes)
            sock.connect(self._addr)
        except OSError as exc:
            sock.close()
            if now - first > self.connect_timeout_s:
                self.broken = f"no recorder listening on {self.name!r} after {self.connect_timeout_s:g} s " \
                              f"({exc.strerror or exc})"
                self._buf.clear()
            return False
        sock.setblocking(False)
        self._sock = sock
        return True

    def topic_id(self, topic: str) -> int:
        """The id of ``topic`` on this stream (announced on first use)."""
        tid = self._ids.get(topic)
        if tid is None:
            tid = len(self._ids)
            if tid >= ANNOUNCE:
                raise ChannelError("too many topics on one recording channel")
            with self._lock:
                self._ids[topic] = tid
                self._buf += announce_frame(tid, topic)
        return tid

    def add(self, topic_id: int, log_time_ns: int, cdr: bytes) -> None:
        """Queue one message (sent at the next :meth:`flush`)."""
        with self._lock:
            if len(self._buf) > self.max_pending_bytes or self.broken is not None:
                self.dropped += 1
                return
            self._buf += message_header(topic_id, log_time_ns, len(cdr))
            self._buf += cdr
            self.sent_messages += 1

    def flush(self) -> None:
        """Send what the socket accepts now; keep the rest. Never blocks."""
        if not self._buf or self.broken is not None:
            return
        with self._lock:
            if self._sock is None and not self._connect():
                return
            assert self._sock is not None
            try:
                n = self._sock.send(self._buf)
            except BlockingIOError:
                return
            except OSError as exc:  # the recorder went away: the bag check counts what never arrived
                self.broken = exc.strerror or str(exc)
                self._buf.clear()
                return
            del self._buf[:n]

    @property
    def pending_bytes(self) -> int:
        return len(self._buf)

    def close(self, timeout_s: float = 2.0) -> bool:
        """Send the backlog (blocking, up to ``timeout_s``), then close; True when all of it went out."""
        deadline = time.monotonic() + timeout_s
        while self._sock is None and self._buf and self.broken is None and time.monotonic() < deadline:
            with self._lock:
                self._connect()
            time.sleep(self.retry_s)
        ok = not self._buf
        with self._lock:
            if self._sock is not None:
                if self._buf and self.broken is None:
                    try:
                        self._sock.settimeout(max(0.01, deadline - time.monotonic()))
                        self._sock.sendall(self._buf)
                        self._buf.clear()
                        ok = True
                    except OSError:
                        ok = False
                self._sock.close()
                self._sock = None
        return ok and self.broken is None


class ChannelServer:
    """The recorder's end: accept one stream per publishing process, decode frames on a thread each.

    Args:
        name: the abstract socket name.
        on_message: ``(topic, log_time_ns, cdr)`` for every message (called from reader threads).
        on_announce: ``(topic)`` once per process and topic.
        on_error: ``(text)`` for a malformed stream or a refused peer (that stream is closed).
        socket_buffer_bytes: kernel receive buffer asked for per stream [bytes].
    """

    def __init__(self, name: str, on_message: Callable[[str, int, bytes], None],
                 on_announce: Callable[[str], None] = lambda t: None,
                 on_error: Callable[[str], None] = lambda s: None,
                 socket_buffer_bytes: int = SOCKET_BUFFER_BYTES) -> None:
        self.name = name
        self.socket_buffer_bytes = socket_buffer_bytes
        self.on_message, self.on_announce, self.on_error = on_message, on_announce, on_error
        self._srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self._srv.bind(_address(name))
        except OSError as exc:
            self._srv.close()
            raise ChannelError(f"cannot listen on recording channel {name!r}: {exc.strerror or exc}") from None
        self._srv.listen(64)
        self._threads: list[threading.Thread] = []
        self._conns: list[socket.socket] = []
        self._lock = threading.Lock()
        self._closing = False
        self.connections = 0
        self._accept = threading.Thread(target=self._accept_loop, name="mrm-channel-accept", daemon=True)
        self._accept.start()

    def _accept_loop(self) -> None:
        while True:
            try:
                conn, _ = self._srv.accept()
            except OSError:
                return  # the listening socket was shut down (close)
            self._handle(conn)

    def _handle(self, conn: socket.socket) -> None:
        """A new stream: check the peer, then read it on its own thread."""
        conn.setblocking(True)
        creds = conn.getsockopt(socket.SOL_SOCKET, socket.SO_PEERCRED, struct.calcsize("3i"))
        _pid, uid, _gid = struct.unpack("3i", creds)
        if uid != os.getuid():
            self.on_error(f"recording channel: refused a peer of uid {uid}")
            conn.close()
            return
        conn.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, self.socket_buffer_bytes)
        t = threading.Thread(target=self._read_loop, args=(conn,), name="mrm-channel-read", daemon=True)
        with self._lock:
            self.connections += 1
            self._conns.append(conn)
            self._threads.append(t)
        t.start()

    def _read_loop(self, conn: socket.socket) -> None:
        names: dict[int, str] = {}
        buf = bytearray()
        try:
            while True:
                chunk = conn.recv(1 << 20)
                if not chunk:
                    break
                buf += chunk
                used = decode_frames(buf, names, self.on_message, self.on_announce)
                del buf[:used]
            if buf:
                self.on_error(f"recording channel: stream ended inside a frame ({len(buf)} bytes)")
        except ChannelError as exc:
            self.on_error(str(exc))
        except OSError as exc:
            if not self._closing:
                self.on_error(f"recording channel: {exc.strerror or exc}")
        finally:
            conn.close()

    def close(self, timeout_s: float = 5.0) -> None:
        """Stop accepting (a stream already connected but not yet accepted is still read); wait for the
        open streams to end (their writers close them) up to ``timeout_s``."""
        self._closing = True
        self._srv.setblocking(False)
        while True:
            try:
                conn, _ = self._srv.accept()
            except OSError:
                break
            self._handle(conn)
        try:
            self._srv.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self._srv.close()
        self._accept.join(timeout_s)
        with self._lock:
            threads = list(self._threads)
        for t in threads:
            t.join(timeout_s)
        for c in self._conns:  # a writer that never closed: end its stream
            try:
                c.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass


def decode_frames(buf: bytes | bytearray, names: dict[int, str], on_message: Callable[[str, int, bytes], None],
                  on_announce: Callable[[str], None] = lambda t: None) -> int:
    """Decode the complete frames at the start of ``buf``; returns the bytes used (a partial frame stays).

    Raises:
        ChannelError: a frame too short for its kind, or a message on a topic id never announced.
    """
    pos, end = 0, len(buf)
    mv = memoryview(buf)
    while end - pos >= 6:
        (length,) = _LEN.unpack_from(buf, pos)
        if end - pos - 4 < length:
            break
        (tid,) = struct.unpack_from("<H", buf, pos + 4)
        body = pos + 6
        if tid == ANNOUNCE:
            if length < 4:
                raise ChannelError(f"recording channel: announce frame of {length} bytes")
            (new_id,) = struct.unpack_from("<H", buf, body)
            topic = bytes(mv[body + 2:pos + 4 + length]).decode()
            names[new_id] = topic
            on_announce(topic)
        else:
            if length < 10:
                raise ChannelError(f"recording channel: message frame of {length} bytes")
            name = names.get(tid)
            if name is None:
                raise ChannelError(f"recording channel: message on topic id {tid}, never announced")
            (log_ns,) = struct.unpack_from("<q", buf, body)
            on_message(name, log_ns, bytes(mv[body + 8:pos + 4 + length]))
        pos += 4 + length
    mv.release()
    return pos


def encode_frames(items: Iterable[tuple[str, int, bytes]]) -> bytes:
    """The stream a writer sends for ``(topic, log_time_ns, cdr)`` items (announcing each topic once)."""
    ids: dict[str, int] = {}
    out = bytearray()
    for topic, log_ns, cdr in items:
        if topic not in ids:
            ids[topic] = len(ids)
            out += announce_frame(ids[topic], topic)
        out += message_header(ids[topic], log_ns, len(cdr)) + cdr
    return bytes(out)


__all__ = ["ANNOUNCE", "ChannelError", "ChannelServer", "ChannelWriter", "ENV_CHANNEL", "ENV_TOPICS",
           "channel_topics", "decode_frames", "encode_frames"]
