"""mrm_common.ros.diagnostics: the node's status (and its parts) published as contract CDR, read back
with rosbags' decoder (an independent one) — names, levels, messages, hardware ids, key values."""

from __future__ import annotations

from mrm_common import messages as M

from mrm_common import message_decoding as MD
from mrm_common.ros.diagnostics import ERROR, OK, Diagnostics


class _Pub:
    def __init__(self, topic: str) -> None:
        self.topic_name, self.sent = topic, []

    def publish(self, data) -> None:
        self.sent.append(data)

    def get_subscription_count(self) -> int:
        return 3


class _Clock:
    def now(self):
        return type("T", (), {"nanoseconds": 12_000_000_345})()


class _Node:
    def __init__(self) -> None:
        self.publishers: list[_Pub] = [_Pub("/mrm/joint_states")]
        self.subscriptions: list = []

    def create_publisher(self, _type, topic, _qos):
        p = _Pub(topic)
        self.diag_pub = p
        return p

    def create_timer(self, _period, cb):
        return cb

    def guard(self, cb):
        return cb

    def get_name(self) -> str:
        return "can_bridge"

    def get_fully_qualified_name(self) -> str:
        return "/mrm/can_bridge"

    def get_clock(self):
        return _Clock()


def test_status_and_parts_as_cdr():
    node = _Node()
    d = Diagnostics(node, lambda: (ERROR, "compliant_stop", {"cycle": 7, "bus_load": "0.29"}), 1.0,
                    parts=lambda: [("joint_1_module", OK, "ENABLED", "can node 1", {"torque": "0.1"})])
    d.publish()
    arr = MD.decode(M.DIAGNOSTIC_ARRAY, node.diag_pub.sent[-1])
    assert arr.header.stamp.sec == 12 and arr.header.stamp.nanosec == 345
    main, part = arr.status
    assert (main.name, main.level, main.message, main.hardware_id) == ("can_bridge", ERROR, "compliant_stop",
                                                                       "/mrm/can_bridge")
    kv = {v.key: v.value for v in main.values}
    assert kv["cycle"] == "7" and kv["bus_load"] == "0.29" and kv["matched:/mrm/joint_states"] == "3"
    assert (part.name, part.level, part.message, part.hardware_id) == ("can_bridge/joint_1_module", OK, "ENABLED",
                                                                       "can node 1")
    assert {v.key: v.value for v in part.values} == {"torque": "0.1"}
    assert d.worst_publish_ms > 0.0
