"""mrm_common.channel_relay: the recorder's lossy copy of the view's topics (filtered, in order,
never blocking, reconnecting to a view that comes late or comes back)."""

from __future__ import annotations

import os
import random
import struct
import threading
import time

import pytest

from mrm_common import channel_relay as R
from mrm_common.channel_relay import ChannelRelay, relay_from_env
from mrm_common.record_channel import ChannelServer


def _name() -> str:
    return f"mrm-relay-test-{os.getpid()}-{random.getrandbits(32):08x}"


def _wait(cond, timeout_s: float = 5.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.01)
    return cond()


def _pump(relay: ChannelRelay, cond, topic: str = "/mrm/joint_states", timeout_s: float = 5.0) -> bool:
    """Forward a message every 5 ms until ``cond()`` (flushes and reconnects happen on forward)."""
    end, k = time.monotonic() + timeout_s, 0
    while time.monotonic() < end:
        relay.forward(topic, k * 20_000_000, b"pump")   # 20 ms apart: each in a window of its own
        k += 1
        if cond():
            return True
        time.sleep(0.005)
    return cond()


@pytest.fixture(autouse=True)
def quick_reconnect(monkeypatch):
    monkeypatch.setattr(R, "RECONNECT_S", 0.1)


def test_only_the_named_topics_in_order_to_a_view_that_comes_late():
    name = _name()
    relay = ChannelRelay(name, frozenset({"/mrm/joint_states", "/mrm/wrench"}), window_s=0.0)
    relay.forward("/mrm/joint_states", 0, b"before the view")   # nobody listens: kept or dropped, never an error
    got: list[tuple[str, int, bytes]] = []
    srv = ChannelServer(name, lambda t, ln, d: got.append((t, ln, d)))
    try:
        assert _pump(relay, lambda: any(d == b"pump" for _, _, d in got)), "the relay never reached the view"
        sent = [("/mrm/wrench" if k % 3 else "/mrm/joint_states", 10_000 + k, bytes([k % 256]) * (k % 50))
                for k in range(300)]
        for t, ln, d in sent:
            relay.forward(t, ln, d)
            relay.forward("/mrm/clock", ln, b"not for the view")
        relay.forward("/mrm/joint_states", 99_999, b"last")
        time.sleep(R.FLUSH_PERIOD_S * 2)
        relay.forward("/mrm/joint_states", 100_000, b"flush")
        assert _wait(lambda: any(d == b"flush" for _, _, d in got))
        after = [m for m in got if m[2] != b"pump" and 10_000 <= m[1] < 200_000]
        assert after[:len(sent)] == sent   # every one, in order, nothing else in between
        assert all(t != "/mrm/clock" for t, _, _ in got)
        assert relay.connections == 1
    finally:
        relay.close()
        srv.close(timeout_s=1.0)


def test_a_view_that_does_not_read_never_blocks_the_recorder():
    name = _name()
    release = threading.Event()
    got = []

    def stuck(t, ln, d):
        release.wait(10.0)
        got.append(ln)

    srv = ChannelServer(name, stuck, socket_buffer_bytes=R.RELAY_SOCKET_BYTES)
    relay = ChannelRelay(name, frozenset({"/mrm/joint_states"}), window_s=0.0)
    try:
        assert _pump(relay, lambda: relay.connections == 1)
        n = 20_000
        payload = b"x" * 200   # 4 MB in all: far more than the kernel buffers and the backlog hold
        t0 = time.monotonic()
        for k in range(n):
            relay.forward("/mrm/joint_states", k, payload)
        took = time.monotonic() - t0
        assert took < 10.0, f"forwarding blocked: {took:.1f} s"   # a blocking send would hang until release
        assert relay.dropped > 0
        assert relay.dropped < n
    finally:
        release.set()
        relay.close()
        srv.close(timeout_s=1.0)


def test_a_view_that_comes_back_is_fed_again():
    name = _name()
    relay = ChannelRelay(name, frozenset({"/mrm/wrench"}))
    first: list[bytes] = []
    srv = ChannelServer(name, lambda t, ln, d: first.append(d))
    assert _pump(relay, lambda: len(first) > 0, topic="/mrm/wrench")
    srv.close(timeout_s=1.0)
    for k in range(50):   # the view is gone: its stream breaks, the relay drops and looks again
        relay.forward("/mrm/wrench", k, b"while away")
        time.sleep(0.002)
    second: list[bytes] = []
    srv2 = ChannelServer(name, lambda t, ln, d: second.append(d))
    try:
        assert _pump(relay, lambda: b"pump" in second, topic="/mrm/wrench"), "the relay did not come back"
        assert relay.connections == 2
    finally:
        relay.close()
        srv2.close(timeout_s=1.0)


def _stamped(stamp_ns: int, body: bytes = b"") -> bytes:
    """CDR of a message that starts with a std_msgs/Header (encapsulation, stamp sec/nanosec, ...)."""
    return b"\x00\x01\x00\x00" + struct.pack("<iI", stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000) + body


def test_one_message_per_topic_and_window_of_one_cycle():
    """1 s of a 1 kHz graph (stamps from 0.5 s, the wall clock running 1.3x slower than the stamps):
    one joint_states and one wrench per 1/120 s window of *stamp*, the same stamps for both (a pair of
    one cycle); the critic (no header) per window of log time. Oracle: the first stamp of each window."""
    name = _name()
    got: list[tuple[str, int, bytes]] = []
    srv = ChannelServer(name, lambda t, ln, d: got.append((t, ln, d)))
    topics = frozenset({"/mrm/joint_states", "/mrm/wrench", "/mrm/joint_1/critic"})
    relay = ChannelRelay(name, topics, stamped=frozenset({"/mrm/joint_states", "/mrm/wrench"}))
    try:
        assert _pump(relay, lambda: relay.connections == 1, topic="/mrm/joint_1/critic")
        got.clear()
        w = round(1e9 * R.WINDOW_S)
        t0, wall0 = 500_000_000, 10**15
        for k in range(1000):
            stamp, wall = t0 + k * 1_000_000, wall0 + int(k * 1_300_000)
            relay.forward("/mrm/joint_states", wall, _stamped(stamp, b"q"))
            relay.forward("/mrm/wrench", wall + 10, _stamped(stamp, b"f"))
            relay.forward("/mrm/joint_1/critic", wall, b"\x00\x01\x00\x00w")
            if k % 100 == 0:
                time.sleep(R.FLUSH_PERIOD_S)
        time.sleep(R.FLUSH_PERIOD_S * 2)
        relay.forward("/mrm/joint_1/critic", wall0 * 2, b"flush")
        assert _wait(lambda: any(d == b"flush" for _, _, d in got))
        stamps = {t: [int.from_bytes(d[4:8], "little") * 10**9 + int.from_bytes(d[8:12], "little")
                      for tt, _, d in got if tt == t] for t in ("/mrm/joint_states", "/mrm/wrench")}
        expect = sorted({min(s for s in range(t0, t0 + 10**9, 10**6) if s // w == win)
                         for win in {s // w for s in range(t0, t0 + 10**9, 10**6)}})
        assert stamps["/mrm/joint_states"] == expect
        assert stamps["/mrm/wrench"] == expect
        critic = [ln for t, ln, d in got if t == "/mrm/joint_1/critic" and wall0 <= ln < 2 * wall0]
        assert len(critic) == len({(wall0 + int(k * 1_300_000)) // w for k in range(1000)})
        assert 115 <= len(expect) <= 122
    finally:
        relay.close()
        srv.close(timeout_s=1.0)
    with pytest.raises(ValueError):
        ChannelRelay(name, topics, window_s=-1.0)


def test_from_env(monkeypatch):
    monkeypatch.delenv(R.ENV_VIEW_CHANNEL, raising=False)
    assert relay_from_env() is None
    monkeypatch.setenv(R.ENV_VIEW_CHANNEL, _name())
    monkeypatch.setenv(R.ENV_VIEW_TOPICS, "")
    assert relay_from_env() is None   # nothing to forward: no relay
    monkeypatch.setenv(R.ENV_VIEW_TOPICS, "/mrm/joint_states,/mrm/wrench")
    relay = relay_from_env(frozenset({"/mrm/wrench", "/mrm/other"}))
    assert relay is not None and relay.topics == frozenset({"/mrm/joint_states", "/mrm/wrench"})
    assert relay.stamped == frozenset({"/mrm/wrench"})
    relay.close()
    with pytest.raises(ValueError):
        ChannelRelay("", frozenset({"/a"}))
