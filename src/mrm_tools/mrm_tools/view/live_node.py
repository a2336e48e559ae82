"""``mrm view`` on a running graph: the ``mrm_view`` node feeds the contract topics into a ViewServer.

Its own process, normal scheduling (never SCHED_FIFO), niced: it cannot take a core from the
loop. Subscriptions are raw (no message conversion) and best-effort, depth 1, for the cyclic
topics, so a slow view never makes a reliable writer in the loop wait for acknowledgements
(DDS sends to best-effort readers without any); the latched topics (robot_description,
run_info, enable, estop) are reliable transient-local as published.

The cyclic topics are **polled**, not spun: their subscriptions belong to a second node that no
executor serves, and a timer at :data:`POLL_TIMES_DISPLAY` × the display rate takes the newest
sample of each (DDS keeps only that one). A spun subscription costs the view a Python callback per
message — at 1 kHz on a busy 2-core machine more CPU than a niced process gets, so it fell behind
and showed ≈ 10 Hz; polled, the view's cost follows the display rate, not the control rate.
"""

from __future__ import annotations

import os
import sys

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from mrm_common import topics as T
from mrm_common.ros.diagnostics import OK, Diagnostics
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.qos import topic_qos
from mrm_tools.view.display import LATCHED
from mrm_tools.view.server import DEFAULT_PORT, DEFAULT_RATE_HZ, ViewServer

BEST_EFFORT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
VIEW_QOS = os.environ.get("MRM_VIEW_QOS", "best_effort")
"""``best_effort`` (default): best-effort depth 1 for the cyclic topics (the loop's writers never keep
or resend anything for the view); ``contract``: the topics' own QoS (reliable keep-last)."""
NOT_SHOWN = (T.CLOCK, T.INTENTION_CARTESIAN, T.HUMAN_FORCE_TRUE)
"""Not subscribed: every message the view takes costs it a callback (≈10-30 µs at 1 kHz per topic)."""
SHOWN_PER_JOINT = (T.EFFORT_COMMAND, T.CRITIC)
"""Per-joint topics the view shows; subscribed once robot_description tells the number of joints."""
POLL_TIMES_DISPLAY = 2.0
"""Polls per display period (two: a sample per display window even when the two clocks drift)."""
MAX_TAKES_PER_POLL = 64
"""At most this many samples taken from one subscription per poll (contract QoS keeps up to 10)."""


def _msg_class(msgtype: str):
    pkg, _, name = msgtype.split("/")
    mod = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(mod, name)


class ViewNode(MrmNode):
    """Subscribes to every contract topic and hands each message's bytes to ``server.feed``."""

    def __init__(self, server: ViewServer) -> None:
        super().__init__("mrm_view")
        self.server = server
        self.received = 0
        self.n_subscribed = 0
        rate = server.rate.window_ns and 1e9 / server.rate.window_ns
        # display rate 0 = every message: then the cyclic topics are spun too (polling keeps the newest only)
        self.polled = MrmNode("mrm_view_polled") if rate else None  # never added to an executor
        self.poll_subs: list = []
        self.polls = 0
        for t in T.GLOBAL_TOPICS:
            if t not in NOT_SHOWN:
                self._subscribe(t)
        if rate:
            self.create_timer(1.0 / (POLL_TIMES_DISPLAY * rate), self.guard(self.poll))
        self.diag = Diagnostics(self, self.collect, 1.0)
        self.get_logger().info(f"serving ws://127.0.0.1:{server.port} (display rate {rate:g} Hz)")

    def collect(self) -> tuple[int, str, dict[str, str]]:
        """The view's own numbers: messages received, shown (passed the display rate), skipped; 3D frames."""
        r = self.server.rate
        return OK, f"serving ws://127.0.0.1:{self.server.port}", {
            "received": str(self.received), "shown": str(r.passed), "skipped": str(r.skipped), "polls": str(self.polls),
            "frames_3d": str(self.server.frames)}

    def _subscribe(self, t: T.TopicInfo) -> None:
        cls = _msg_class(t.msgtype)
        qos = topic_qos(t) if t.name in LATCHED or VIEW_QOS == "contract" else BEST_EFFORT
        if t.name in LATCHED or self.polled is None:  # latched: rare and must not be missed; or every message
            self.create_subscription(cls, t.name, self.guard(self._receiver(t.name, t.msgtype)), qos, raw=True)
            return
        sub = self.polled.create_subscription(cls, t.name, lambda _m: None, qos, raw=True)
        self.poll_subs.append((t.name, t.msgtype, sub))

    def poll(self) -> None:
        """Take the newest sample of every polled topic and show it."""
        self.polls += 1
        for topic, msgtype, sub in list(self.poll_subs):
            newest = None
            with sub.handle:
                for _ in range(MAX_TAKES_PER_POLL):
                    got = sub.handle.take_message(sub.msg_type, True)
                    if got is None:
                        break
                    newest = got[0]
            if newest is not None:
                self.on_message(topic, msgtype, newest)

    def close(self) -> None:
        if self.polled is not None:
            self.polled.destroy_node()

    def _receiver(self, topic: str, msgtype: str):
        # one positional parameter only: a callback that can take two gets (message, message_info)
        return lambda data: self.on_message(topic, msgtype, data)

    def on_message(self, topic: str, msgtype: str, data: bytes) -> None:
        self.received += 1
        self.server.feed(topic, self.get_clock().now().nanoseconds, data, msgtype)
        scene = self.server.scene
        if scene is not None and scene.n > self.n_subscribed:
            for i in range(self.n_subscribed + 1, scene.n + 1):
                for t in SHOWN_PER_JOINT:
                    self._subscribe(t.for_joint(i))
            self.n_subscribed = scene.n


def serve_live(host: str = "127.0.0.1", port: int = DEFAULT_PORT, rate_hz: float = DEFAULT_RATE_HZ) -> int:
    """Run the live view until Ctrl-C (exit code as :func:`run_node`)."""
    try:
        os.nice(int(os.environ.get("MRM_VIEW_NICE", "10")))   # below normal work; SCHED_FIFO loop nodes preempt it anyway
    except (OSError, ValueError):
        pass
    os.environ["MRM_RT_PRIORITY"] = "0"
    server = ViewServer(host, port, rate_hz)
    try:
        return run_node(lambda: ViewNode(server), [sys.argv[0]], "mrm_view")
    finally:
        server.stop()


def main() -> None:
    """``python -m mrm_tools.view.live_node [PORT [RATE_HZ]]`` (what ``mrm launch --view`` starts)."""
    port = int(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_PORT
    rate = float(sys.argv[2]) if len(sys.argv) > 2 else DEFAULT_RATE_HZ
    sys.exit(serve_live(port=port, rate_hz=rate))


if __name__ == "__main__":
    main()
