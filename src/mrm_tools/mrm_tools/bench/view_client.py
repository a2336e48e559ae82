"""The load test's Foxglove client: subscribes to what a person watching the live view would, and
counts what arrives per wall second (``mrm bench --only realtime``, the ``+ view`` cases).

Only the WebSocket framing of the Foxglove protocol (``foxglove.sdk.v1``): ``advertise`` (JSON),
``subscribe`` (JSON), message data (binary: op 1, u32 subscription id, u64 log time, payload). The
payloads are not decoded (the suite's client, tests/view/fox_client.py, checks schemas and content);
here only their arrival counts, the way the app would load the machine.
"""

from __future__ import annotations

import json
import socket
import struct
import threading
import time
from dataclasses import dataclass, field

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect
from websockets.typing import Subprotocol

WATCHED = ("/mrm/joint_states", "/mrm/wrench", "/tf", "/mrm/view/markers")
"""The channels the rate is asked of (issue 14: joint states, transforms and force)."""
EDGE_S = 1.0
"""Arrivals this close to the first or last one are left out of the rate [s] (start-up, shutdown)."""


@dataclass
class ViewCount:
    """Arrival times [s, monotonic] per watched channel."""

    arrivals: dict[str, list[float]] = field(default_factory=dict)
    error: str = ""

    def rates_hz(self) -> dict[str, float]:
        """Messages per wall second of each channel, over its arrivals less :data:`EDGE_S` at both ends."""
        out = {}
        for topic, t in self.arrivals.items():
            if len(t) < 3 or t[-1] - t[0] <= 2 * EDGE_S:
                out[topic] = 0.0
                continue
            a, b = t[0] + EDGE_S, t[-1] - EDGE_S
            out[topic] = sum(1 for x in t if a <= x <= b) / (b - a)
        return out


def watch(port: int, stop: threading.Event, connect_timeout_s: float = 120.0,
          topics: tuple[str, ...] = WATCHED) -> ViewCount:
    """Connect to ws://127.0.0.1:port (waiting for the view up to ``connect_timeout_s``), subscribe to
    ``topics``, count until ``stop`` is set or the server closes."""
    count = ViewCount({t: [] for t in topics})
    end = time.monotonic() + connect_timeout_s
    while not stop.is_set():
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            break
        except OSError:
            if time.monotonic() > end:
                count.error = f"no view on port {port} after {connect_timeout_s:g} s"
                return count
            time.sleep(0.2)
    by_sub: dict[int, str] = {}
    try:
        with connect(f"ws://127.0.0.1:{port}", subprotocols=[Subprotocol("foxglove.sdk.v1"), Subprotocol("foxglove.websocket.v1")],
                     max_size=None) as ws:
            while not stop.is_set():
                try:
                    m = ws.recv(timeout=0.1)
                except TimeoutError:
                    continue
                if isinstance(m, str):
                    d = json.loads(m)
                    if d.get("op") == "advertise":
                        subs = []
                        for c in d["channels"]:
                            if c["topic"] in topics:
                                sid = len(by_sub) + 1
                                by_sub[sid] = c["topic"]
                                subs.append({"id": sid, "channelId": c["id"]})
                        if subs:
                            time.sleep(0.05)   # foxglove-sdk accepts a new channel's subscription a moment later
                            ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    continue
                if len(m) >= 13 and m[0] == 1:
                    topic = by_sub.get(struct.unpack_from("<I", m, 1)[0])
                    if topic is not None:
                        count.arrivals[topic].append(time.monotonic())
    except ConnectionClosed:
        pass   # the run ended
    except OSError as exc:
        count.error = f"view connection: {exc}"
    return count
