"""The live view's ROS-free pieces: the header stamp of CDR bytes, the newest pair of one cycle, the poll thread."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from mrm_common import messages as M

from mrm_common import message_decoding as MD
from mrm_tools.view.display import header_stamp, newest_pair
from mrm_tools.view.live_node import PollThread


def _js(t: int) -> bytes:
    return M.encode_joint_state(t, M.joint_names(2), np.zeros(2), np.zeros(2), np.zeros(2))


def _wr(t: int) -> bytes:
    return M.encode_wrench_stamped(t, np.array([float(t), 0.0, 0.0]))


def test_header_stamp_reads_sec_and_nanosec():
    t = 12 * 1_000_000_000 + 345_678_901
    assert header_stamp(_js(t)) == t == header_stamp(_wr(t))
    assert MD.decode(M.JOINT_STATE, _js(t)).header.stamp.sec == 12   # the same bytes, the full decoder agrees
    assert header_stamp(b"\x00\x01") is None


def test_newest_pair_is_the_newest_common_stamp_not_the_newest_of_each():
    js = [_js(t) for t in (5, 6, 7)]            # the bridge had published cycle 7's joint_states ...
    wr = [_wr(t) for t in (4, 5, 6)]            # ... but not yet its wrench when the poll took them
    a, b = newest_pair(js, wr)
    assert header_stamp(a) == header_stamp(b) == 6


def test_newest_pair_none_without_a_common_stamp():
    assert newest_pair([_js(3)], [_wr(4)]) is None
    assert newest_pair([], [_wr(4)]) is None


class _Log:
    def __init__(self) -> None:
        self.warnings: list[str] = []

    def warning(self, text: str) -> None:
        self.warnings.append(text)


def test_poll_thread_polls_survives_a_failing_poll_and_stops():
    calls = []
    enough = threading.Event()

    def poll() -> None:
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("take failed")
        if len(calls) >= 5:
            enough.set()

    log = _Log()
    th = PollThread(poll, 0.002, log)
    assert enough.wait(5.0), len(calls)
    th.stop()
    n = len(calls)
    assert not th._thread.is_alive()
    assert log.warnings == ["view poll failed: RuntimeError: take failed"]
    assert len(calls) == n   # stopped: no poll after stop()


def test_poll_thread_rejects_a_bad_period():
    with pytest.raises(ValueError, match="poll period"):
        PollThread(lambda: None, 0.0, _Log())


def test_relayed_samples_keep_pairs_of_one_cycle_and_the_newest_of_the_rest(monkeypatch):
    """The view's end of the recorder's relay: joint_states/wrench keep PAIR_DEPTH samples, so a poll
    finds the newest pair of one stamp; every other topic its newest; a take empties it; a relay
    from the recorder's side (ChannelRelay) reaches it through the channel."""
    import os
    import random
    import time

    from mrm_common import channel_relay as R
    from mrm_tools.view import relayed_samples as L
    from mrm_tools.view.display import PAIR_DEPTH

    name = f"mrm-view-relay-{os.getpid()}-{random.getrandbits(32):08x}"
    monkeypatch.setenv(R.ENV_VIEW_CHANNEL, name)
    monkeypatch.setenv(R.ENV_VIEW_TOPICS, "/mrm/joint_states,/mrm/wrench,/mrm/joint_1/critic")
    fed = L.RelayedSamples.from_env(_Log())
    assert fed is not None and "/mrm/wrench" in fed.topics
    try:
        for t in range(1, 21):
            fed.put("/mrm/joint_states", t, _js(t))
            if t < 20:   # cycle 20's wrench not in yet
                fed.put("/mrm/wrench", t, _wr(t))
            fed.put("/mrm/joint_1/critic", t, bytes([t]))
        got = fed.take()
        assert len(got["/mrm/joint_states"][1]) == PAIR_DEPTH
        assert got["/mrm/joint_1/critic"][1] == [bytes([20])]
        a, b = newest_pair(got["/mrm/joint_states"][1], got["/mrm/wrench"][1])
        assert header_stamp(a) == header_stamp(b) == 19
        assert fed.take() == {}
        relay = R.ChannelRelay(name, fed.topics, stamped=frozenset({"/mrm/joint_states", "/mrm/wrench"}),
                               window_s=0.0)
        end, before = time.monotonic() + 5.0, fed.received
        while time.monotonic() < end and fed.received == before:
            relay.forward("/mrm/wrench", 0, _wr(123))
            time.sleep(0.01)
        relay.close()
        assert header_stamp(fed.take()["/mrm/wrench"][1][-1]) == 123
    finally:
        fed.close()
    monkeypatch.delenv(R.ENV_VIEW_CHANNEL)
    assert L.RelayedSamples.from_env(_Log()) is None


def test_launch_with_view_relays_exactly_what_the_view_shows(tmp_path):
    """`mrm launch --view`: the recorder and the view get one relay channel carrying the cycle topics the
    view draws (not player_state, clock, cartesian intention, true force); the view runs at SCHED_FIFO 1
    when the loop is real time, at normal priority otherwise; no relay without the view."""
    from mrm_common import channel_relay as R
    from mrm_common.record_channel import ENV_CHANNEL
    from mrm_tools.launcher import Graph, LaunchPlan
    from mrm_tools.view.display import shown_topics
    from mrm_tools.view.live_node import VIEW_PRIORITY_ENV, view_priority

    g = Graph(LaunchPlan(scenario="nominal", out_dir=str(tmp_path / "v"), view_port=8765, rt_priority=20), 2)
    relayed = set(g.env[R.ENV_VIEW_TOPICS].split(","))
    assert relayed == shown_topics(2) & set(g.desc.channel_topics)
    assert {"/mrm/joint_states", "/mrm/wrench", "/mrm/joint_2/critic", "/mrm/joint_1/effort_command"} <= relayed
    assert not relayed & {"/mrm/joint_1/player_state", "/mrm/intention_cartesian", "/mrm/human/force_true"}
    assert g.env[R.ENV_VIEW_CHANNEL] != g.env[ENV_CHANNEL]
    assert view_priority(20) == 1 and view_priority(0) == 0
    assert VIEW_PRIORITY_ENV not in g.env   # set only in the view's own environment (Graph.start)
    g2 = Graph(LaunchPlan(scenario="nominal", out_dir=str(tmp_path / "n")), 2)
    assert R.ENV_VIEW_CHANNEL not in g2.env
