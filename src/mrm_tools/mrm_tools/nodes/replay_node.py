"""rclpy side of ``mrm replay``: one node ``mrm_replay`` publishing a bag's raw CDR.

``rclpy.publisher.Publisher.publish`` accepts ``bytes`` and publishes them as an
already serialized message of the publisher's type (``publish_raw``), so no message
is deserialized here. Each topic is published with the QoS recorded in the bag
(``offered_qos_profiles``): latched topics stay transient-local. ``/clock`` is
generated from the bag times by :mod:`mrm_tools.replay`.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable, MutableMapping, Sequence
from pathlib import Path

from mrm_common import topics as T
from mrm_common.errors import BagError
from mrm_common.scenario import config_dir
from mrm_common.topics import QosSpec
from mrm_tools.replay import (
    DEFAULT_CLOCK_HZ,
    BagTopic,
    PacedClock,
    ReplayStats,
    TopicSelection,
    play,
)

def localhost_environment(env: MutableMapping[str, str] | None = None) -> MutableMapping[str, str]:
    """Default the DDS environment to localhost only (contract "Network"), keeping what the user set."""
    env = os.environ if env is None else env
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    profile = config_dir() / "fastdds_localhost.xml"
    if profile.is_file():
        env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(profile))
        env.setdefault("FASTDDS_DEFAULT_PROFILES_FILE", str(profile))
    return env


def qos_profile(spec: QosSpec):
    """rclpy QoSProfile of a ROS-free QosSpec."""
    try:
        from mrm_common.ros.qos import qos_profile as shared  # graph helper's, when present

        return shared(spec)
    except ImportError:
        pass
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliability == "reliable" else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if spec.durability == "transient_local"
                    else DurabilityPolicy.VOLATILE))


def message_class(msgtype: str):
    """The rosidl Python class of ``pkg/msg/Name`` (or ``pkg/Name``)."""
    parts = msgtype.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise BagError(f"cannot replay message type {msgtype!r}: expected pkg/msg/Name")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError) as exc:
        raise BagError(f"cannot replay {msgtype}: its Python message package is not installed ({exc})") from exc


class RclpySink:
    """One rclpy publisher per replayed topic (and ``/clock``), publishing raw CDR bytes."""

    def __init__(self, node, topics: Sequence[BagTopic], clock: bool) -> None:
        self.node = node
        self.publishers = {}
        for t in topics:
            self.publishers[t.name] = node.create_publisher(message_class(t.msgtype), t.name, qos_profile(t.qos))
        if clock and T.CLOCK.name not in self.publishers:
            self.publishers[T.CLOCK.name] = node.create_publisher(message_class(T.CLOCK.msgtype), T.CLOCK.name,
                                                                  qos_profile(T.CLOCK.qos))

    def publish(self, topic: str, data: bytes) -> None:
        self.publishers[topic].publish(data)

    def wait_for_acks(self, timeout_s: float = 2.0) -> list[str]:
        """Wait until reliable subscribers acknowledged everything (a publisher destroyed right after
        its last message can lose it); returns the topics still unacknowledged."""
        from rclpy.duration import Duration

        return [name for name, pub in self.publishers.items()
                if not pub.wait_for_all_acked(Duration(nanoseconds=int(timeout_s * 1e9)))]

    def subscriber_counts(self) -> dict[str, int]:
        return {name: pub.get_subscription_count() for name, pub in self.publishers.items()}


REALTIME_PRIORITY = 10
"""SCHED_FIFO priority of ``--realtime`` (low: above every normal process, below kernel threads)."""


def request_realtime() -> str:
    """Put this process on SCHED_FIFO; returns what happened (for the log)."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(REALTIME_PRIORITY))
        return f"replay: SCHED_FIFO priority {REALTIME_PRIORITY}"
    except (PermissionError, OSError, AttributeError) as exc:
        return f"replay: real-time priority not granted ({exc}); normal scheduling"


def run_replay(bag: Path | str, selection: TopicSelection, *, rate: float = 1.0, clock: bool = True,
               clock_hz: float = DEFAULT_CLOCK_HZ, loop: bool = False, delay_s: float = 0.5,
               wait_for: Sequence[str] = (), wait_timeout_s: float = 10.0, node_name: str = "mrm_replay",
               log: Callable[[str], None] = print, max_loops: int | None = None,
               realtime: bool = False) -> ReplayStats:
    """Publish ``selection`` of ``bag`` into the ROS graph; returns the timing statistics.

    Args:
        delay_s: wait this long after creating the publishers (discovery) before the first message.
        wait_for: topics that must have at least one subscriber before starting (up to
            ``wait_timeout_s``; then it starts anyway and says so).
        realtime: ask for SCHED_FIFO priority (needs CAP_SYS_NICE; otherwise says so and goes on).
    """
    import time

    localhost_environment()
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    own_context = not rclpy.ok()
    if own_context:
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(node_name)
    try:
        clock = clock and T.CLOCK.name not in {t.name for t in selection.selected}
        sink = RclpySink(node, selection.selected, clock)
        deadline = time.monotonic() + wait_timeout_s
        while wait_for and time.monotonic() < deadline:
            counts = sink.subscriber_counts()
            if all(counts.get(t, 0) > 0 for t in wait_for):
                break
            time.sleep(0.01)
        else:
            if wait_for:
                log(f"replay: no subscriber on {', '.join(t for t in wait_for if not sink.subscriber_counts().get(t))}"
                    f" after {wait_timeout_s:g} s; starting anyway")
        time.sleep(max(0.0, delay_s))
        if realtime:
            log(request_realtime())
        stats = play(bag, sink, selection, rate=rate, clock=clock, clock_hz=clock_hz, loop=loop,
                     pacer=PacedClock(rate), max_loops=max_loops)
        if stats.interrupted:
            log("replay: interrupted")
        unacked = sink.wait_for_acks()
        if unacked:
            log(f"replay: not acknowledged by every subscriber within 2 s: {', '.join(unacked)}")
        return stats
    finally:
        node.destroy_node()
        if own_context and rclpy.ok():
            rclpy.shutdown()
