"""mrm_common.stamp_window: the header stamp of CDR bytes (against the full decoder) and the
first-message-per-window rule (against a direct enumeration)."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common import messages as M

from mrm_common import message_decoding as MD
from mrm_common.stamp_window import StampWindow, header_stamp


def test_header_stamp_equals_the_decoder():
    for t in (0, 1, 999_999_999, 12 * 10**9 + 345_678_901):
        data = M.encode_wrench_stamped(t, np.zeros(3))
        st = MD.decode(M.WRENCH_STAMPED, data).header.stamp
        assert header_stamp(data) == t == st.sec * 10**9 + st.nanosec
    assert header_stamp(b"\x00\x01\x00\x00\x01") is None


def test_first_per_window_per_topic_and_reset():
    w = StampWindow(10)
    times = [0, 3, 9, 10, 25, 26, 40]
    passed = [t for t in times if w.passes("/a", t)]
    assert passed == [0, 10, 25, 40]   # the first of windows 0, 1, 2, 4
    assert w.passes("/b", 3)           # topics apart
    assert not w.passes("/a", 41)
    w.reset()
    assert w.passes("/a", 41)
    assert all(StampWindow(0).passes("/a", 5) for _ in range(3))
    with pytest.raises(ValueError):
        StampWindow(-1)
