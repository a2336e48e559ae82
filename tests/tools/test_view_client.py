"""mrm_tools.bench.view_client: the load test's rate of arrivals (the socket side runs in
tests/graph/test_realtime_load.py against a real view)."""

from __future__ import annotations

import threading

import pytest

from mrm_tools.bench.view_client import EDGE_S, ViewCount, watch


def test_rate_over_the_middle_of_the_arrivals():
    steady = [k / 50.0 for k in range(251)]                        # 50 Hz for 5 s
    burst = [0.0] * 40 + [k / 10.0 for k in range(1, 51)]          # start-up burst, then 10 Hz
    c = ViewCount({"/tf": steady, "/mrm/wrench": burst, "/x": [0.0, 0.5, 1.0], "/y": []})
    r = c.rates_hz()
    assert r["/tf"] == pytest.approx(50.0, rel=0.02)
    assert r["/mrm/wrench"] == pytest.approx(10.0, rel=0.05)       # the burst is within EDGE_S of the start
    assert r["/x"] == 0.0 and r["/y"] == 0.0                       # spans ≤ 2·EDGE_S give no rate
    assert EDGE_S == 1.0


def test_no_view_is_an_error_not_a_hang():
    import socket
    with socket.socket() as s:   # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    c = watch(port, threading.Event(), connect_timeout_s=0.5)
    assert "no view on port" in c.error and all(not v for v in c.arrivals.values())
