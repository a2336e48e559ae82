"""The launcher's own rclpy node: run_info, enable/estop (latched) and the readiness gate.

Also the independent observer used by the graph tests: it can sample topics, read
``/diagnostics`` and introspect publishers (types and QoS) without taking part in the cycle.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from std_msgs.msg import Bool, String

from mrm_common import topics as T
from mrm_common.ros.qos import topic_qos


class OperatorNode(Node):
    """Publishes run_info / enable / estop (transient-local) and watches /diagnostics."""

    def __init__(self, name: str = "mrm_launcher", namespace: str = T.NAMESPACE, **node_kwargs) -> None:
        super().__init__(name, namespace=T.normalize_namespace(namespace), **node_kwargs)
        self.pub_run_info = self.create_publisher(String, T.RUN_INFO.relative, topic_qos(T.RUN_INFO))
        self.pub_enable = self.create_publisher(Bool, T.ENABLE.relative, topic_qos(T.ENABLE))
        self.pub_estop = self.create_publisher(Bool, T.ESTOP.relative, topic_qos(T.ESTOP))
        self.diagnostics: dict[str, tuple[float, int, str, dict[str, str]]] = {}
        self.diag_log: list[tuple[float, str, int, str, dict[str, str]]] = []
        self.create_subscription(DiagnosticArray, T.DIAGNOSTICS.relative, self._on_diag, topic_qos(T.DIAGNOSTICS))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        now = time.monotonic()
        for st in msg.status:
            level = st.level[0] if isinstance(st.level, (bytes, bytearray)) else int(st.level)
            values = {kv.key: kv.value for kv in st.values}
            self.diagnostics[st.name] = (now, level, st.message, values)
            self.diag_log.append((now, st.name, level, st.message, values))

    def latest_values(self, name: str) -> dict[str, str] | None:
        """The key values of the newest ``/diagnostics`` status of ``name`` (None: none received yet)."""
        d = self.diagnostics.get(name)
        return d[3] if d else None

    def publish_run_info(self, text: str) -> None:
        self.pub_run_info.publish(String(data=text))

    def enable(self, value: bool = True) -> None:
        self.pub_enable.publish(Bool(data=value))

    def estop(self, value: bool = True) -> None:
        self.pub_estop.publish(Bool(data=value))

    def spin_for(self, seconds: float, until: Callable[[], bool] | None = None) -> bool:
        """Spin this node for up to ``seconds``; True as soon as ``until()`` holds."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if until is not None and until():
                return True
            rclpy.spin_once(self, timeout_sec=0.02)
        return until() if until is not None else True

    def matches_missing(self, nodes: list[str], min_subscribers: dict[str, int], since: float) -> list[str]:
        """Publisher-side matches the nodes report (``matched:<topic>`` in /diagnostics after ``since``):
        what is still short of ``min_subscribers`` (the operator's own enable/estop included)."""
        missing = []
        reported: dict[str, int] = {}
        for name in nodes:
            d = self.diagnostics.get(name)
            if d is None or d[0] < since:
                missing.append(f"{name}: no fresh diagnostics")
                continue
            for key, value in d[3].items():
                if key.startswith("matched:"):
                    topic = key[len("matched:"):]
                    reported[topic] = reported.get(topic, 0) + int(value)
                elif key.startswith("matched_publishers:") and int(value) < 1 and not key.endswith(
                        ("/" + T.ESTOP.relative, "/" + T.ENABLE.relative, T.CLOCK.name)):
                    missing.append(f"{name}: no publisher matched on {key.split(':', 1)[1]}")
        for topic, k in min_subscribers.items():
            if topic in (T.ENABLE.in_namespace(self.get_namespace()).name, T.ESTOP.in_namespace(self.get_namespace()).name):
                have = min(self.pub_enable.get_subscription_count(), self.pub_estop.get_subscription_count())
            elif topic in reported:
                have = reported[topic]
            else:
                continue
            if have < k:
                missing.append(f"{topic}: {have}/{k} matched")
        return missing

    def graph_ready(self, nodes: list[str], min_subscribers: dict[str, int], min_publishers: dict[str, int]) -> list[str]:
        """What is still missing (empty list = ready): node names, subscriber and publisher counts.

        A node counts as up when the ROS graph lists its name or its status arrived on /diagnostics:
        the names travel on their own topic (``ros_discovery_info``), and a CI run once saw none of
        them for 60 s while every endpoint count had matched."""
        missing = []
        have = set(self.get_node_names()) | set(self.diagnostics)
        missing += [f"node {n}" for n in nodes if n not in have]
        for topic, k in min_subscribers.items():
            c = self.count_subscribers(topic)
            if c < k:
                missing.append(f"{topic}: {c}/{k} subscribers")
        for topic, k in min_publishers.items():
            c = self.count_publishers(topic)
            if c < k:
                missing.append(f"{topic}: {c}/{k} publishers")
        return missing
