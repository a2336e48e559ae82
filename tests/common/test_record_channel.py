"""mrm_common.record_channel: the recorder's local stream (framing, order, no loss, never blocking)."""

from __future__ import annotations

import os
import random
import socket
import struct
import threading
import time

import pytest

from mrm_common.record_channel import (ANNOUNCE, ChannelError, ChannelServer, ChannelWriter, channel_topics,
                                       decode_frames, encode_frames)


def _name() -> str:
    return f"mrm-test-{os.getpid()}-{random.getrandbits(32):08x}"


def _items(rng: random.Random, n: int) -> list[tuple[str, int, bytes]]:
    topics = ["/mrm/joint_states", "/mrm/wrench", "/mrm/joint_1/effort_command", "/clock"]
    return [(rng.choice(topics), rng.randrange(0, 2**62), rng.randbytes(rng.randrange(0, 300))) for _ in range(n)]


@pytest.mark.parametrize("seed", range(5))
def test_frames_round_trip_whatever_the_chunking(seed):
    """Decoding a stream cut into random chunks gives back every message, in order (independent oracle:
    the list that was encoded)."""
    rng = random.Random(seed)
    items = _items(rng, 200)
    stream = encode_frames(items)
    got, announced, names = [], [], {}
    buf, pos = bytearray(), 0
    while pos < len(stream):
        step = rng.randrange(1, 97)
        buf += stream[pos:pos + step]
        pos += step
        del buf[:decode_frames(buf, names, lambda t, ln, d: got.append((t, ln, d)), announced.append)]
    assert not buf
    assert got == items
    assert sorted(announced) == sorted({t for t, _, _ in items})


def test_malformed_frames_are_errors():
    with pytest.raises(ChannelError, match="never announced"):
        decode_frames(struct.pack("<IHq", 10, 3, 0), {}, lambda *a: None)
    with pytest.raises(ChannelError, match="message frame of"):
        decode_frames(struct.pack("<IH", 2, 0) + b"\0" * 8, {0: "/x"}, lambda *a: None)
    with pytest.raises(ChannelError, match="announce frame of"):
        decode_frames(struct.pack("<IH", 2, ANNOUNCE) + b"\0" * 8, {}, lambda *a: None)
    # an incomplete frame is not an error: it waits for more bytes
    assert decode_frames(encode_frames([("/a", 1, b"xyz")])[:-1], {}, lambda *a: None) > 0
    assert channel_topics(" ") == frozenset({" "}) and channel_topics("") == frozenset()
    with pytest.raises(ChannelError):
        ChannelWriter("bad\0name")


def test_writer_before_server_then_everything_in_order():
    """The writer may start before the recorder listens: it queues and connects later; nothing is lost."""
    name = _name()
    w = ChannelWriter(name, retry_s=0.01)
    tid = w.topic_id("/mrm/joint_states")
    sent = [(tid, k, struct.pack("<d", k * 0.5)) for k in range(2000)]
    for t, k, d in sent[:500]:
        w.add(t, k, d)
    w.flush()  # nobody listens yet: kept
    assert not w.connected and w.pending_bytes > 0 and w.broken is None
    got: list = []
    srv = ChannelServer(name, lambda topic, ln, d: got.append((topic, ln, d)))
    for t, k, d in sent[500:]:
        w.add(t, k, d)
        w.flush()
    assert w.close(5.0)
    srv.close()
    assert [(ln, d) for _, ln, d in got] == [(k, d) for _, k, d in sent]
    assert {t for t, _, _ in got} == {"/mrm/joint_states"} and srv.connections == 1


def test_flush_never_blocks_on_a_stalled_recorder_and_close_delivers_the_backlog():
    name = _name()
    srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    srv.bind("\0" + name)
    srv.listen(1)
    w = ChannelWriter(name, retry_s=0.0)
    tid = w.topic_id("/t")
    payload = b"x" * 1000
    w.add(tid, 0, payload)
    w.flush()
    conn, _ = srv.accept()  # accepted, but nobody reads
    n = 20_000  # ≈ 20 MB: far beyond the kernel buffers
    t0 = time.monotonic()
    for k in range(n):
        w.add(tid, k, payload)
        if k % 50 == 0:
            w.flush()
    assert time.monotonic() - t0 < 30.0  # it returned: never waited for the reader
    assert w.pending_bytes > 1_000_000 and w.dropped == 0
    received = bytearray()

    def reader():
        while True:
            chunk = conn.recv(1 << 20)
            if not chunk:
                return
            received.extend(chunk)

    th = threading.Thread(target=reader)
    th.start()
    assert w.close(30.0)
    th.join(30.0)
    got = []
    decode_frames(received, {}, lambda t, ln, d: got.append(ln))
    assert got == [0, *range(n)]  # the first message, then all n in order
    conn.close()
    srv.close()


def test_backlog_beyond_its_bound_is_dropped_and_counted():
    w = ChannelWriter(_name(), max_pending_bytes=10_000, connect_timeout_s=60.0)
    tid = w.topic_id("/t")
    for k in range(100):
        w.add(tid, k, b"y" * 500)
    assert w.dropped > 0 and w.sent_messages + w.dropped == 100
    assert w.pending_bytes <= 10_000 + 600


def test_a_writer_without_recorder_gives_up_after_its_timeout():
    w = ChannelWriter(_name(), connect_timeout_s=0.05, retry_s=0.0)
    w.add(w.topic_id("/t"), 1, b"z")
    w.flush()
    time.sleep(0.1)
    w.flush()
    assert w.broken is not None and "no recorder" in w.broken
    w.add(0, 2, b"z")
    assert w.dropped == 1
