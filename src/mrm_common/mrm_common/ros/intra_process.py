"""In-process hand-over between the nodes of one process: rclcpp's intra-process model for rclpy.

rclpy has no intra-process communication: two nodes of one process talk through DDS
(serialise, loop back through the network stack, wake the executor, deserialise). In a
composed process (:func:`activate`, then the nodes, then :meth:`IntraProcess.finalize`) every
:class:`~mrm_common.ros.node.MrmNode` publisher and subscription goes through here:

* a subscription to a topic that a node *of this process* publishes is served in-process only
  (it gets no DDS subscription): the publisher hands the message (the CDR bytes the hot path
  publishes, or a message object) directly to its callback; bytes published with the sample they
  encode go as an :class:`~mrm_common.ros.in_process_message.InProcessMessage`, which the reader
  reads without decoding (:mod:`mrm_common.ros.wire`). Such a subscription therefore
  takes data only from its own process — e.g. a composed bridge takes ``effort_command`` only
  from its in-process controllers, never from another process on the network;
* every subscription to a topic with no in-process publisher (``enable``, ``estop``; with the
  plant in its own process also ``joint_states`` and ``wrench``) is a DDS subscription, created
  at :meth:`~IntraProcess.finalize`; the process' raw readers of one topic share one DDS
  subscription (:class:`SharedTake`: one take and one copy per message, not one per node);
* a publisher also publishes on DDS whenever DDS has a subscriber (recorder, observers):
  with none, the DDS write is skipped (it is the largest cost left per message). Its writer
  history is deep (:data:`mrm_common.ros.qos.WRITER_HISTORY_DEPTH`): a reader that lags (the
  recorder) loses nothing unless it falls that many samples behind.

Hand-over is a trampoline, never a recursive call: ``publish`` only queues; the queue is
drained after the outermost callback returns (:meth:`MrmNode.guard` calls :meth:`exit`), so a
lockstep cycle (bridge publishes → players → command → bridge steps → publishes …) runs as a
flat loop. A drain that used about ``budget_s`` of its thread's CPU (not of the wall clock: a
preempted drain kept nobody waiting) yields to the executor (a timer resumes it), so timers,
``estop`` and diagnostics keep being served while a lockstep run goes flat out.

Every publisher counts what it published (:class:`CountingPublisher`, also outside a composed
process): the launcher compares the counts with the bag (no message lost).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from rclpy.qos import DurabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.timer import Timer

if TYPE_CHECKING:
    from mrm_common.ros.node import MrmNode  # node.py builds on this module

from mrm_common.ros import record_link
from mrm_common.ros.in_process_message import InProcessMessage, in_process_message

DRAIN_BUDGET_S = 0.005
"""CPU a drain may use before yielding to the executor [s of thread CPU; between one and two
budgets, as the clock is read only once the wall clock passed one]: far above a real-time
cycle's hand-over (≈ 0.1 ms at 1 kHz, so a real-time drain never yields, however the machine
preempts it), a few lockstep cycles per slice."""

WAKE_DELAY_S = 1e-5
"""A drain that yielded resumes after the executor served what is pending, at the earliest after this [s]."""

DDS_CHECK_PERIOD_S = 0.05
"""How often a publisher re-reads its DDS subscription count [s] (a late subscriber misses at most this)."""

DDS_RECHECK_EMPTY_S = 0.002
"""How long a publisher trusts "no DDS subscriber" [s] (short: a new subscriber of the graph must not wait;
a composed publisher recorded over the channel, which has none, uses DDS_CHECK_PERIOD_S)."""


class CountingPublisher:
    """An rclpy publisher that counts its messages and, in a composed process, hands them over in-process.

    Attributes:
        pub: the rclpy publisher (DDS). count: messages published. topic_name: its topic.
    """

    def __init__(self, pub, msg_type, manager: "IntraProcess | None" = None, tap=None) -> None:
        self.pub = pub
        self.msg_type = msg_type
        self.topic_name = pub.topic_name
        self.count = 0
        self.manager = manager
        self.tap = tap
        """The recording channel's tap (:mod:`mrm_common.ros.record_link`), or None."""
        self._dds = True
        self._dds_checked = -1.0
        # a latched (transient-local) sample is for late joiners too: always written to DDS
        self._latched = _is_transient_local(pub)
        # skip the DDS write when DDS has no subscriber: composed (in-process subscribers need none)
        # or recorded over the channel (the recorder needs none)
        self._maybe_skip = manager is not None or tap is not None
        # composed and recorded over the channel, no subscriber of the graph's own reads this topic over DDS
        # (only observers: a view, `ros2 topic echo`), so "none" is trusted as long as "some"; otherwise a
        # subscriber of the graph (a per-process player, a DDS recorder) must not miss the first samples
        self._empty_recheck_s = DDS_CHECK_PERIOD_S if manager is not None and tap is not None else DDS_RECHECK_EMPTY_S

    def _dds_wanted(self) -> bool:
        if self._latched:
            return True
        now = time.monotonic()
        # a "no subscriber" answer is trusted for a shorter time: a subscriber that just matched
        # (a lockstep player before the first sample) is seen within DDS_RECHECK_EMPTY_S
        if now - self._dds_checked > (DDS_CHECK_PERIOD_S if self._dds else self._empty_recheck_s):
            self._dds_checked = now
            self._dds = self.pub.get_subscription_count() > 0
        return self._dds

    def publish(self, msg, sample: object = None) -> None:
        """Publish ``msg``; ``sample``: what the CDR bytes ``msg`` encode (a :mod:`mrm_common.signals` sample),
        handed with them to the subscribers of this process (DDS and the recorder get the bytes)."""
        self.count += 1
        if self.tap is not None:
            self.tap.add(msg)
        m = self.manager
        if m is not None:
            subs = m.local.get(self.topic_name)
            if subs:
                m.enqueue(subs, msg if sample is None or type(msg) is not bytes else in_process_message(msg, sample))
        if not self._maybe_skip or self._dds_wanted():
            self.pub.publish(msg)

    def get_subscription_count(self) -> int:
        """DDS subscriptions matched (in-process subscribers are not counted: they need no DDS)."""
        return self.pub.get_subscription_count()

    def wait_for_all_acked(self, timeout_s: float) -> bool:
        """Block until every reliable DDS subscriber acknowledged every sample (or ``timeout_s``)."""
        from rclpy.duration import Duration

        try:
            return bool(self.pub.wait_for_all_acked(Duration(nanoseconds=int(timeout_s * 1e9))))
        except Exception:  # noqa: BLE001 - best effort at shutdown (best-effort QoS, context gone)
            return False

    def __getattr__(self, name):
        return getattr(self.pub, name)


@dataclass
class LocalSubscription:
    """A subscription of a composed process' node; ``dds`` is its rclpy subscription, if it needs one."""

    node: "MrmNode"
    msg_type: type
    topic_name: str
    callback: Callable
    qos: object
    raw: bool
    kwargs: dict = field(default_factory=dict)
    dds: Any = None
    """The rclpy Subscription when the topic has no in-process publisher (rclpy is untyped here)."""
    manager: "IntraProcess | None" = None

    def get_publisher_count(self) -> int:
        local = self.manager.publishers.get(self.topic_name, 0) if self.manager else 0
        return local + (self.dds.get_publisher_count() if self.dds is not None else 0)


class SharedTake:
    """The callback of a DDS subscription that several nodes of the process read: the message is
    taken (and its CDR bytes copied out) once and handed to each reader in turn, in the order they
    subscribed. Bytes are immutable: no reader can change what the next one sees. Each reader is a
    node's guarded callback (:meth:`MrmNode.guard`), so one reader's error stops only its node."""

    def __init__(self, manager: "IntraProcess") -> None:
        self.readers: list[Callable] = []
        self.manager = manager
        self.dds: Any = None

    def __call__(self, data: bytes) -> None:
        m = self.manager
        # one callback for all readers: what they publish is handed over (and sent to the
        # recorder) once, after every reader has the message
        m.enter()
        try:
            for reader in self.readers:
                reader(data)
        finally:
            m.exit()


class IntraProcess:
    """The hand-over of one composed process (see module docstring)."""

    def __init__(self, budget_s: float = DRAIN_BUDGET_S) -> None:
        self.budget_s = budget_s
        self.local: dict[str, list[LocalSubscription]] = {}
        self.publishers: dict[str, int] = {}
        self.pending: list[LocalSubscription] = []
        self.queue: deque = deque()
        self.depth = 0
        self.draining = False
        self.finalized = False
        self.delivered = 0
        self.yields = 0
        """Drains that used their CPU budget and yielded to the executor (lockstep runs flat out)."""
        self._wake: Timer | None = None
        self.flush: Callable[[], None] = record_link.flush
        """Sends what the process queued for the recorder (:func:`record_link.flush`; a test counts calls)."""
        self.dds_shared: dict[tuple, SharedTake] = {}
        """One DDS subscription per (topic, type, QoS) for the process' raw readers of an outside topic."""

    # ---------------------------------------------------------------- building
    def add_publisher(self, pub, msg_type, tap=None) -> CountingPublisher:
        self.publishers[pub.topic_name] = self.publishers.get(pub.topic_name, 0) + 1
        return CountingPublisher(pub, msg_type, self, tap)

    def add_subscription(self, node, msg_type, topic: str, callback: Callable, qos, raw: bool,
                         kwargs: dict) -> LocalSubscription:
        sub = LocalSubscription(node, msg_type, node.resolve_topic_name(topic), callback, qos, raw, kwargs,
                                manager=self)
        if self.finalized:
            self._connect(sub)
        else:
            self.pending.append(sub)
        return sub

    def _connect(self, sub: LocalSubscription) -> None:
        if self.publishers.get(sub.topic_name):
            self.local.setdefault(sub.topic_name, []).append(sub)
            return
        if not sub.raw or sub.kwargs:
            sub.dds = sub.node.dds_subscription(sub.msg_type, sub.topic_name, sub.callback, sub.qos, raw=sub.raw,
                                                **sub.kwargs)
            return
        # one DDS take per message for every raw reader of the process
        key = (sub.topic_name, sub.msg_type, _qos_key(sub.qos))
        shared = self.dds_shared.get(key)
        if shared is None:
            shared = self.dds_shared[key] = SharedTake(self)
            shared.dds = sub.node.dds_subscription(sub.msg_type, sub.topic_name, shared, sub.qos, raw=True)
        shared.readers.append(sub.callback)
        sub.dds = shared.dds

    def finalize(self, wake_node) -> None:
        """Every node is built: connect each subscription in-process or on DDS; ``wake_node`` hosts the
        guard condition that resumes a drain that yielded."""
        self.finalized = True
        for sub in self.pending:
            self._connect(sub)
        self.pending = []
        # rclpy's EventsExecutor has no guard conditions: a cancelled timer, reset to wake the executor
        wake = wake_node.create_timer(WAKE_DELAY_S, self._on_wake)
        wake.cancel()
        self._wake = wake

    def intra_topics(self) -> list[str]:
        return sorted(self.local)

    # ---------------------------------------------------------------- hand-over
    def enqueue(self, subs: list[LocalSubscription], msg) -> None:
        for s in subs:
            self.queue.append((s, msg))
        if self.depth == 0 and not self.draining:
            self._kick()  # published outside any callback (e.g. at start-up): the executor delivers

    def _kick(self) -> None:
        if self._wake is not None and self._wake.is_canceled():
            self._wake.reset()

    def _on_wake(self) -> None:
        if self._wake is not None:
            self._wake.cancel()
        self.drain()
        self.flush()

    def enter(self) -> None:
        self.depth += 1

    def exit(self) -> None:
        """Leave a callback. Leaving the outermost one drains the queue, then sends what the whole chain
        queued for the recorder in one send (``flush``); the callbacks the drain runs leave at depth 0 too,
        but inside the drain: no send of their own (it was 4 sends per planar2 cycle instead of 1)."""
        self.depth -= 1
        if self.depth == 0 and not self.draining:
            if self.queue:
                self.drain()
            self.flush()

    def drain(self) -> None:
        """Deliver the queued messages in order, including those their callbacks publish (flat loop)."""
        if self.draining:
            return
        self.draining = True
        budget = self.budget_s
        deadline = time.perf_counter() + budget
        cpu_mark = -1.0
        q = self.queue
        try:
            while q:
                sub, msg = q.popleft()
                self.delivered += 1
                sub.callback(_convert(msg, sub))
                if q and time.perf_counter() > deadline:
                    # the budget is this thread's CPU, not the wall clock: a drain the machine
                    # preempted has not kept the executor busy, and yielding then only lets the
                    # bridge's timer run ahead of the players' answers (read only past the wall
                    # deadline: a thread CPU clock read is a system call, ≈ 1.6 µs here)
                    cpu = time.thread_time()
                    if cpu_mark >= 0.0 and cpu - cpu_mark >= budget:
                        self.yields += 1
                        self._kick()  # at least one message per drain: progress even on a stalled machine
                        break
                    if cpu_mark < 0.0:
                        cpu_mark = cpu
                    deadline = time.perf_counter() + budget
        finally:
            self.draining = False


def _convert(msg, sub: LocalSubscription):
    """The message as the subscriber asked for it (CDR bytes for ``raw``, else a message object)."""
    if sub.raw and (type(msg) is InProcessMessage or type(msg) is bytes):  # the hot path: no copy
        return msg
    if isinstance(msg, (bytes, bytearray, memoryview)):
        return bytes(msg) if sub.raw else deserialize_message(bytes(msg), sub.msg_type)
    return serialize_message(msg) if sub.raw else msg


_active: IntraProcess | None = None
_node_options: dict = {}


def active() -> IntraProcess | None:
    """The hand-over of this process, or None (one node per process: plain DDS)."""
    return _active


def activate(budget_s: float = DRAIN_BUDGET_S) -> IntraProcess:
    """Make this a composed process (before its nodes are built)."""
    global _active
    _active = IntraProcess(budget_s)
    return _active


def deactivate() -> None:
    global _active
    _active = None


def node_options() -> dict:
    """rclpy ``Node`` keyword arguments the loader sets for the node being built (its name remap)."""
    return dict(_node_options)


def load_component(factory: Callable, name: str, cli_args: list[str] | None = None):
    """Build one node of a composed process as ``ros2 run … --ros-args -r __node:=name`` would,
    from a no-argument node class (the classes stay as they are: :class:`MrmNode` takes the options)."""
    global _node_options
    _node_options = {"cli_args": ["--ros-args", "-r", f"__node:={name}", *(cli_args or [])]}
    try:
        return factory()
    finally:
        _node_options = {}


def _is_transient_local(pub) -> bool:
    """True when ``pub`` offers transient-local durability (robot_description, run_info, estop, enable)."""
    qos = getattr(pub, "qos_profile", None)
    return qos is not None and qos.durability == DurabilityPolicy.TRANSIENT_LOCAL


def _qos_key(qos) -> tuple:
    """A hashable identity of a QoS profile (rclpy's QoSProfile defines equality, not hashing)."""
    if not hasattr(qos, "reliability"):
        return (qos,)
    return (qos.history, qos.depth, qos.reliability, qos.durability, qos.deadline.nanoseconds,
            qos.lifespan.nanoseconds, qos.liveliness, qos.liveliness_lease_duration.nanoseconds)
