"""The live view's ROS-free pieces: the header stamp of CDR bytes, the newest pair of one cycle, the poll thread."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from mrm_common import messages as M
from mrm_tools.view.display import header_stamp, newest_pair
from mrm_tools.view.live_node import PollThread


def _js(t: int) -> bytes:
    return M.encode_joint_state(t, M.joint_names(2), np.zeros(2), np.zeros(2), np.zeros(2))


def _wr(t: int) -> bytes:
    return M.encode_wrench_stamped(t, np.array([float(t), 0.0, 0.0]))


def test_header_stamp_reads_sec_and_nanosec():
    t = 12 * 1_000_000_000 + 345_678_901
    assert header_stamp(_js(t)) == t == header_stamp(_wr(t))
    assert M.decode(M.JOINT_STATE, _js(t)).header.stamp.sec == 12   # the same bytes, the full decoder agrees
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
