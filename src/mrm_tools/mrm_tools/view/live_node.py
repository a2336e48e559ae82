"""``mrm view`` on a running graph: the ``mrm_view`` node feeds the contract topics into a ViewServer.

Its own process, below the loop: with ``mrm launch --view`` in real time at SCHED_FIFO 1
(:func:`view_priority`: below the recorder and every cycle node, which preempt it at once, but
above normal work), otherwise normal scheduling, niced.

**Under ``mrm launch --view`` the cyclic topics come from the recorder** (:class:`RelayedSamples`,
:mod:`mrm_common.channel_relay`): the recorder already receives every cycle message over the
recording channel and hands the view one per topic and 1/120 s, so the view has no DDS reader on
the loop's topics and the loop's processes write nothing to DDS for it. Only the latched topics
(robot_description, run_info, enable, estop: reliable, transient-local) and ``/diagnostics`` are
DDS subscriptions then.

**Attached to any other graph** (``mrm view``) it reads DDS: raw, best-effort subscriptions, depth
1, for the cyclic topics, so a slow view never makes a reliable writer in the loop wait for
acknowledgements (DDS sends to best-effort readers without any).

Either way the cyclic topics are **polled**, not spun: a plain thread (:class:`PollThread`, its own
monotonic clock) takes the newest sample of each once per display period of **wall time** (from the
relay, or from subscriptions that belong to a second node no executor serves). A spun subscription
costs the view a Python callback per message — at 1 kHz on a busy 2-core machine more CPU than a
niced process gets, so it fell behind and showed ≈ 10 Hz. An rclpy timer in the executor woke only
≈ 22 times a second during a real-time run (session 8: the main thread 71 % in the executor's
wait), and decimating by header stamp capped the view at the display rate × the run's real-time
factor; polled from a thread by wall time, the view shows the display rate whatever the run's pace.
``joint_states`` and ``wrench`` keep a few samples so that a poll finds a pair of one cycle
(:func:`display.newest_pair`).
"""

from __future__ import annotations

import os
import sys
import threading
import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from mrm_common import topics as T
from mrm_common.ros.diagnostics import OK, Diagnostics
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.qos import topic_qos
from mrm_tools.view.display import LATCHED, NOT_SHOWN, PAIR_DEPTH, PAIRED, SHOWN_PER_JOINT, newest_pair
from mrm_tools.view.relayed_samples import RelayedSamples
from mrm_tools.view.server import DEFAULT_PORT, DEFAULT_RATE_HZ, ViewServer

BEST_EFFORT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
VIEW_QOS = os.environ.get("MRM_VIEW_QOS", "best_effort")
"""``best_effort`` (default): best-effort depth 1 for the cyclic topics (the loop's writers never keep
or resend anything for the view); ``contract``: the topics' own QoS (reliable keep-last)."""
MAX_TAKES_PER_POLL = 64
"""At most this many samples taken from one subscription per poll (contract QoS keeps up to 10)."""


VIEW_PRIORITY_ENV = "MRM_VIEW_RT_PRIORITY"
"""Environment variable: the live view's SCHED_FIFO priority (0 or unset: normal scheduling, niced)."""


def view_priority(rt_priority: int) -> int:
    """SCHED_FIFO priority of the live view for a cycle at ``rt_priority`` (0 = normal scheduling).

    The lowest there is (1), below the recorder and every cycle node, which preempt it at once; but
    above normal-priority work. Niced at normal priority on a 2-core machine with a CPU hog, the view
    got a few percent of a core and showed 6-28 Hz (session 10, docs/viewing.md); at SCHED_FIFO 1 it
    takes its ≈ 5 % of a core from the hog, never from the loop."""
    return 1 if rt_priority > 0 else 0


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
        self.poll_cpu_s = 0.0
        """CPU time the polls took [s] (their thread's own, from ``time.thread_time``)."""
        self._lock = threading.Lock()   # the poll thread and the executor's callbacks both feed the server
        self.relayed = RelayedSamples.from_env(self.get_logger()) if rate else None
        for t in T.GLOBAL_TOPICS:
            if t.name not in NOT_SHOWN:
                self._subscribe(t)
        self.poller = PollThread(self.poll, 1.0 / rate, self.get_logger()) if rate else None
        self.diag = Diagnostics(self, self.collect, 1.0)
        self.get_logger().info(f"serving ws://127.0.0.1:{server.port} (display rate {rate:g} Hz)")

    def collect(self) -> tuple[int, str, dict[str, str]]:
        """The view's own numbers: messages received, shown (passed the display rate), skipped; 3D frames."""
        r = self.server.rate
        return OK, f"serving ws://127.0.0.1:{self.server.port}", {
            "received": str(self.received), "shown": str(r.passed), "skipped": str(r.skipped), "polls": str(self.polls),
            "poll_cpu_ms_mean": f"{1e3 * self.poll_cpu_s / max(1, self.polls):.3f}",
            "frames_3d": str(self.server.frames),
            **({"relayed": str(self.relayed.received)} if self.relayed is not None else {})}

    def _subscribe(self, t: T.TopicInfo) -> None:
        if self.relayed is not None and t.name in self.relayed.topics:
            return   # the recorder relays it (mrm launch --view): no DDS reader, nothing asked of the loop
        cls = _msg_class(t.msgtype)
        qos = topic_qos(t) if t.name in LATCHED or VIEW_QOS == "contract" else BEST_EFFORT
        if t.name in LATCHED or self.polled is None:  # latched: rare and must not be missed; or every message
            self.create_subscription(cls, t.name, self.guard(self._receiver(t.name, t.msgtype)), qos, raw=True)
            return
        if t.name in PAIRED and qos is BEST_EFFORT:
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PAIR_DEPTH, reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)
        sub = self.polled.create_subscription(cls, t.name, lambda _m: None, qos, raw=True)
        self.poll_subs.append((t.name, t.msgtype, sub))

    def poll(self) -> None:
        """Take what every polled topic holds and show its newest sample (joint_states and wrench: the
        newest pair of one cycle), undecimated: the poll's period is the display rate."""
        with self._lock:
            self.polls += 1
            c0 = time.thread_time()
            taken: dict[str, tuple[str | None, list[bytes]]] = {}
            for topic, msgtype, sub in list(self.poll_subs):
                got: list[bytes] = []
                with sub.handle:
                    for _ in range(MAX_TAKES_PER_POLL):
                        msg = sub.handle.take_message(sub.msg_type, True)
                        if msg is None:
                            break
                        got.append(msg[0])
                if got:
                    taken[topic] = (msgtype, got)
            if self.relayed is not None:
                taken.update(self.relayed.take())
            pair = newest_pair(taken[PAIRED[0]][1], taken[PAIRED[1]][1]) if all(t in taken for t in PAIRED) else None
            for topic, (msgtype, got) in taken.items():
                data = pair[PAIRED.index(topic)] if pair is not None and topic in PAIRED else got[-1]
                self._show(topic, msgtype, data, decimate=False)
            self.poll_cpu_s += time.thread_time() - c0

    def close(self) -> None:
        if self.poller is not None:
            self.poller.stop()
        if self.relayed is not None:
            self.relayed.close()
        if self.polled is not None:
            self.polled.destroy_node()

    def _receiver(self, topic: str, msgtype: str):
        # one positional parameter only: a callback that can take two gets (message, message_info)
        return lambda data: self.on_message(topic, msgtype, data)

    def on_message(self, topic: str, msgtype: str, data: bytes) -> None:
        """A spun subscription's message (latched topics; every topic at display rate 0)."""
        with self._lock:
            self._show(topic, msgtype, data, decimate=True)

    def _show(self, topic: str, msgtype: str | None, data: bytes, decimate: bool) -> None:
        self.received += 1
        self.server.feed(topic, self.get_clock().now().nanoseconds, data, msgtype, decimate=decimate)
        scene = self.server.scene
        if scene is not None and scene.n > self.n_subscribed:
            for i in range(self.n_subscribed + 1, scene.n + 1):
                for t in SHOWN_PER_JOINT:
                    self._subscribe(t.for_joint(i))
            self.n_subscribed = scene.n


class PollThread:
    """Calls ``poll`` every ``period_s`` of monotonic wall time from a daemon thread until :meth:`stop`.

    A late poll is not made up for (the next one is a period after it): the view shows the newest
    sample, so catching up would only repeat it."""

    def __init__(self, poll, period_s: float, logger) -> None:
        if not period_s > 0:
            raise ValueError(f"poll period must be > 0 s, got {period_s}")
        self.period_s = period_s
        self._poll = poll
        self._logger = logger
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mrm_view_poll", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            try:
                self._poll()
            except Exception as exc:   # noqa: BLE001 — a failed poll is logged, the view goes on
                if self._stop.is_set():
                    return
                self._logger.warning(f"view poll failed: {type(exc).__name__}: {exc}")
            next_t = max(next_t + self.period_s, time.monotonic())
            self._stop.wait(max(0.0, next_t - time.monotonic()))

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)


def _schedule(priority: str) -> str:
    """SCHED_FIFO at ``priority`` (> 0, where permitted), else normal scheduling niced by ``MRM_VIEW_NICE``
    (10): below every process of the loop either way. Returns what happened (for the log)."""
    try:
        prio = int(priority)
    except ValueError:
        prio = 0
    if prio > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio))
            return f"SCHED_FIFO priority {prio} (below the loop and the recorder)"
        except OSError as exc:   # PermissionError without CAP_SYS_NICE
            why = f"SCHED_FIFO {prio} not permitted ({exc.strerror or exc}); "
    else:
        why = ""
    try:
        os.nice(int(os.environ.get("MRM_VIEW_NICE", "10")))
    except (OSError, ValueError):
        pass
    return f"{why}normal scheduling, nice {os.nice(0)}"


def serve_live(host: str = "127.0.0.1", port: int = DEFAULT_PORT, rate_hz: float = DEFAULT_RATE_HZ) -> int:
    """Run the live view until Ctrl-C (exit code as :func:`run_node`)."""
    os.environ["MRM_RT_PRIORITY"] = "0"   # run_node must not raise it to the loop's priority
    print(f"[mrm_view] {_schedule(os.environ.get(VIEW_PRIORITY_ENV, '0'))}", flush=True)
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
