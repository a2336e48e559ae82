"""``/diagnostics`` from every node: one DiagnosticStatus per node with key values."""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray

from mrm_common import messages as M

from mrm_common.ros.qos import topic_qos
from mrm_common.topics import DIAGNOSTICS

OK, WARN, ERROR = 0, 1, 2
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR"}

MATCH_POLL_S = 0.05
"""While the node's DDS matches settle, how often they are read [s]: a change is published at once."""
MATCH_SETTLED_S = 5.0
"""The match watch ends this long after the last change [s]; the periodic status reports later ones."""


class RateMeter:
    """Counts events; :meth:`rate_hz` is the rate since the previous call [Hz]."""

    def __init__(self) -> None:
        self.count = 0
        self._last_count = 0
        self._last_t = time.monotonic()

    def tick(self) -> None:
        self.count += 1

    def rate_hz(self) -> float:
        now = time.monotonic()
        dt = now - self._last_t
        r = (self.count - self._last_count) / dt if dt > 0 else 0.0
        self._last_t, self._last_count = now, self.count
        return r


class DropCounter:
    """Dropped input messages per ``topic`` and reason; key values ``dropped_<topic>_<reason>``."""

    def __init__(self) -> None:
        self.counts: Counter = Counter()

    def drop(self, topic: str, reason: str) -> None:
        self.counts[(topic, reason)] += 1

    def total(self, topic: str | None = None) -> int:
        return sum(c for (t, _), c in self.counts.items() if topic is None or t == topic)

    def values(self) -> dict[str, str]:
        out = {"dropped_total": str(self.total())}
        for (topic, reason), c in sorted(self.counts.items()):
            out[f"dropped_{topic.strip('/').replace('/', '.')}_{reason}"] = str(c)
        return out


class Diagnostics:
    """Publishes the node's status on ``/diagnostics`` every ``period_s``.

    Args:
        node: the rclpy node (its name is the status name).
        collect: returns ``(level, message, key values)``.
        period_s: publish period [s].
        parts: optionally returns more statuses in the same array, each ``(name, level, message, hardware_id,
            key values)`` (e.g. one per joint module with its CAN node as hardware id).
    """

    def __init__(self, node, collect: Callable[[], tuple[int, str, dict[str, str]]], period_s: float = 1.0,
                 parts: Callable[[], list[tuple[str, int, str, str, dict[str, str]]]] | None = None) -> None:
        self.node = node
        self.collect = collect
        self.parts = parts
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS.relative, topic_qos(DIAGNOSTICS))
        # housekeeping: into the slack after a tick where the process has a cycle timer (ros/cycle_timer.py)
        timer = getattr(node, "create_background_timer", node.create_timer)
        self.timer = timer(period_s, node.guard(self.publish))
        self.worst_publish_ms = 0.0  # longest publish [ms] (collect() included): must stay far below T
        # start-up: the launcher's readiness gate waits for fresh matched:<topic> counts; at one status a
        # second it waited 1-3 s after discovery had matched everything. A change is published at once.
        self._matched_seen: dict[str, str] | None = None
        self._matched_changed = time.monotonic()
        self._watch = timer(MATCH_POLL_S, node.guard(self._watch_matches))

    def matched(self) -> dict[str, str]:
        """Readiness: ``matched:<topic>`` = subscriptions matched by each of the node's publishers,
        ``matched_publishers:<topic>`` = publishers matched by each of its subscriptions."""
        out = {}
        skip = (DIAGNOSTICS.name, "/rosout", "/parameter_events")
        for pub in self.node.publishers:
            if pub.topic_name not in skip:
                out[f"matched:{pub.topic_name}"] = str(pub.get_subscription_count())
        for sub in self.node.subscriptions:
            if sub.topic_name not in skip:
                out[f"matched_publishers:{sub.topic_name}"] = str(sub.get_publisher_count())
        return out

    def _watch_matches(self) -> None:
        now = time.monotonic()
        matched = self.matched()
        if matched != self._matched_seen:
            self._matched_seen, self._matched_changed = matched, now
            self.publish(matched)
        elif now - self._matched_changed > MATCH_SETTLED_S:
            self._watch.cancel()

    def publish_final(self, wait_s: float = 0.5) -> None:
        """Publish now and wait (at most ``wait_s``) until every reader acknowledged it: the last
        status of a node that is about to stop must not die with its writer."""
        from rclpy.duration import Duration

        self.publish()
        self.pub.wait_for_all_acked(Duration(nanoseconds=int(wait_s * 1e9)))

    def publish(self, matched: dict[str, str] | None = None) -> None:
        """Publish the status now (``matched``: :meth:`matched` if it was just read)."""
        t0 = time.perf_counter()
        self._publish(matched if matched is not None else self.matched())
        self.worst_publish_ms = max(self.worst_publish_ms, (time.perf_counter() - t0) * 1e3)

    def _publish(self, matched: dict[str, str]) -> None:
        # contract CDR (mrm_common.messages), not message objects: a bridge's array of ≈ 60 key values
        # costs a tick otherwise (can_bridge at 500 Hz missed one SYNC a second at its diagnostics)
        level, message, values = self.collect()
        values = {**values, **matched}
        statuses = [M.DiagnosticStatusEntry(level, self.node.get_name(), message,
                                            self.node.get_fully_qualified_name(), values)]
        for name, lvl, msg, hw, kv in (self.parts() if self.parts is not None else []):
            statuses.append(M.DiagnosticStatusEntry(lvl, f"{self.node.get_name()}/{name}", msg, hw, kv))
        self.pub.publish(M.encode_diagnostic_array(self.node.get_clock().now().nanoseconds, statuses))
