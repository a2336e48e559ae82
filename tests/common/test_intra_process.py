"""mrm_common.ros.intra_process: the in-process hand-over (trampoline, routing, conversion, counts),
with stand-in nodes and publishers (no DDS, no executor)."""

from __future__ import annotations

import sys

import pytest

from mrm_common.ros import intra_process as ip


class FakeTimer:
    def __init__(self, cb):
        self.cb, self.cancelled = cb, False

    def cancel(self):
        self.cancelled = True

    def is_canceled(self):
        return self.cancelled

    def reset(self):
        self.cancelled = False


class FakeNode:
    def __init__(self):
        self.dds: list[str] = []
        self.dds_callbacks: list = []
        self.timers: list[FakeTimer] = []

    def resolve_topic_name(self, t):
        return t

    def dds_subscription(self, msg_type, topic, cb, qos, raw=False, **kw):
        self.dds.append(topic)
        self.dds_callbacks.append(cb)
        return object()

    def create_timer(self, period, cb):
        self.timers.append(FakeTimer(cb))
        return self.timers[-1]


class FakePub:
    def __init__(self, topic, subscribers=0):
        self.topic_name, self.sent, self.subscribers = topic, [], subscribers

    def publish(self, m):
        self.sent.append(m)

    def get_subscription_count(self):
        return self.subscribers


def build(budget_s=1.0):
    m = ip.IntraProcess(budget_s)
    node = FakeNode()
    return m, node


def test_routing_local_vs_dds_and_counts():
    m, node = build()
    got = []
    pub = m.add_publisher(FakePub("/a", subscribers=1), None)
    m.add_subscription(node, None, "/a", got.append, None, True, {})
    m.add_subscription(node, None, "/enable", got.append, None, False, {})
    m.finalize(node)
    assert node.dds == ["/enable"]  # no in-process publisher: a DDS subscription
    assert m.intra_topics() == ["/a"]
    m.enter()
    pub.publish(b"x")
    assert got == []  # nothing is delivered inside the publishing callback
    m.exit()
    assert got == [b"x"]
    assert pub.count == 1 and pub.pub.sent == [b"x"]  # DDS has a subscriber: published there too


def test_raw_readers_of_an_outside_topic_share_one_dds_subscription():
    from rclpy.qos import QoSProfile

    m, node = build()
    a, b, obj = [], [], []
    reliable, other = QoSProfile(depth=10), QoSProfile(depth=1)
    m.add_subscription(node, None, "/js", a.append, reliable, True, {})
    m.add_subscription(node, None, "/js", b.append, QoSProfile(depth=10), True, {})  # equal QoS, new object
    m.add_subscription(node, None, "/js", obj.append, reliable, False, {})  # wants message objects: its own
    m.add_subscription(node, None, "/js", obj.append, other, True, {})  # other QoS: its own
    m.finalize(node)
    assert node.dds == ["/js", "/js", "/js"]
    node.dds_callbacks[0](b"sample")
    assert a == [b"sample"] and b == [b"sample"] and obj == []  # one take, both readers, in order


def test_no_dds_publish_without_subscriber():
    m, node = build()
    pub = m.add_publisher(FakePub("/a", subscribers=0), None)
    m.finalize(node)
    pub.publish(b"x")
    assert pub.count == 1 and pub.pub.sent == []


def test_lockstep_chain_is_a_flat_loop_in_order():
    """bridge → player → bridge … 20 000 times: no recursion (far past the recursion limit), FIFO order."""
    m, node = build(budget_s=1e6)
    js = m.add_publisher(FakePub("/js"), None)
    cmd = m.add_publisher(FakePub("/cmd"), None)
    seen = []
    depth = {"max": 0, "now": 0}
    n = 20_000
    assert n > sys.getrecursionlimit()

    def guarded(fn):
        def w(data):
            m.enter()
            depth["now"] += 1
            depth["max"] = max(depth["max"], depth["now"])
            try:
                fn(data)
            finally:
                depth["now"] -= 1
                m.exit()
        return w

    def player(data):
        seen.append(("player", int(data)))
        cmd.publish(data)

    def bridge(data):
        seen.append(("bridge", int(data)))
        if int(data) + 1 < n:
            js.publish(str(int(data) + 1).encode())

    m.add_subscription(node, None, "/js", guarded(player), None, True, {})
    m.add_subscription(node, None, "/cmd", guarded(bridge), None, True, {})
    m.finalize(node)
    guarded(lambda _d: js.publish(b"0"))(b"")
    assert len(seen) == 2 * n
    assert seen[:4] == [("player", 0), ("bridge", 0), ("player", 1), ("bridge", 1)]
    assert depth["max"] == 1  # every callback ran at depth 1


def test_a_long_drain_yields_to_the_executor():
    m, node = build(budget_s=0.0)  # every message over budget: one per drain, then the wake timer
    pub = m.add_publisher(FakePub("/a"), None)
    got = []
    m.add_subscription(node, None, "/a", got.append, None, True, {})
    m.finalize(node)
    wake = node.timers[0]
    assert wake.cancelled  # idle: no timer runs
    for i in range(3):
        pub.publish(bytes([i]))  # outside a callback: the executor is woken
    assert not wake.cancelled and got == []
    for _ in range(10):
        if not wake.cancelled:
            wake.cb()
    assert got == [b"\x00", b"\x01", b"\x02"]
    assert wake.cancelled


def test_conversion_raw_and_objects():
    from std_msgs.msg import String
    from rclpy.serialization import serialize_message

    m, node = build()
    pub = m.add_publisher(FakePub("/s"), String)
    raw, obj = [], []
    m.add_subscription(node, String, "/s", raw.append, None, True, {})
    m.add_subscription(node, String, "/s", obj.append, None, False, {})
    m.finalize(node)
    m.enter()
    pub.publish(String(data="hi"))
    pub.publish(serialize_message(String(data="cdr")))
    m.exit()
    assert raw[0] == serialize_message(String(data="hi")) and obj[1].data == "cdr" and obj[0].data == "hi"


def test_load_component_passes_the_name_remap():
    seen = {}

    def factory():
        seen.update(ip.node_options())
        return "node"

    assert ip.load_component(factory, "joint_2_controller") == "node"
    assert seen["cli_args"] == ["--ros-args", "-r", "__node:=joint_2_controller"]
    assert ip.node_options() == {}


@pytest.fixture(autouse=True)
def _inactive():
    yield
    ip.deactivate()


def test_one_send_to_the_recorder_per_outermost_callback_and_its_drain():
    """A cycle (bridge tick → estimator → two players → bridge) queues for the recorder in every callback;
    it goes out in one send when the outermost callback is done, not once per callback the drain runs."""
    m, node = build(budget_s=1e6)
    sends: list[int] = []
    queued: list[str] = []
    m.flush = lambda: sends.append(len(queued))
    js = m.add_publisher(FakePub("/js"), None)
    intent = m.add_publisher(FakePub("/intention"), None)
    cmd = m.add_publisher(FakePub("/cmd"), None)

    def guarded(name, fn):
        def w(data):
            m.enter()
            try:
                queued.append(name)   # what a tap would queue while the callback publishes
                fn(data)
            finally:
                m.exit()
        return w

    m.add_subscription(node, None, "/js", guarded("estimator", intent.publish), None, True, {})
    for j in (1, 2):
        m.add_subscription(node, None, "/intention", guarded(f"player{j}", cmd.publish), None, True, {})
    got = []
    m.add_subscription(node, None, "/cmd", guarded("bridge_cmd", got.append), None, True, {})
    m.finalize(node)
    for k in range(3):
        guarded("tick", lambda _d, k=k: js.publish(bytes([k])))(b"")
    assert got == [b"\x00", b"\x00", b"\x01", b"\x01", b"\x02", b"\x02"]
    # one send per tick, after all 6 callbacks of its chain (tick, estimator, 2 players, 2 command receipts)
    assert sends == [6, 12, 18]
