"""``recorder`` node: every contract topic → the run's bag (rosbag2 v9, MCAP, cdr).

Raw subscriptions (``raw=True``): the CDR bytes go straight to
:class:`mrm_common.bag.BagWriter` (threaded: the callback only enqueues), nothing is
deserialised on the hot path. Each topic is subscribed with its contract reliability and
durability but a deep reader history (``queue_depth``): the DDS thread acknowledges every
sample at once even when Python falls behind, so the publishers' keep-last-10 history never
overwrites a sample the recorder has not taken. The bag stores the contract QoS. Log time: the
wall clock in real time; in lockstep the run's own clock (the newest ``/clock``), as rosbag2 with
``use_sim_time``. Ctrl-C / SIGTERM (rclpy's handlers shut
the context down) end the spin loop and :meth:`Recorder.close` finalises the bag.

Jazzy equivalent (same topics and QoS, see docs/graph.md)::

    ros2 bag record -s mcap -o BAG --qos-profile-overrides-path config/params/recorder_qos.yaml \
        --regex '^/mrm/.*|^/diagnostics$|^/clock$'
"""

from __future__ import annotations

import os
import struct
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

from mrm_common import topics as T
from mrm_common.bag import BagWriter, TopicSpec
from mrm_common.channel_relay import relay_from_env
from mrm_common.errors import ParameterError
from mrm_common.messages import HEADER_TYPES
from mrm_common.record_channel import ENV_CHANNEL, ENV_TOPICS, ChannelServer, channel_topics
from mrm_common.ros.diagnostics import ERROR, OK, Diagnostics
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.qos import qos_profile
from mrm_common.ros.run_params import declare_common, load_node_scenario
from mrm_common.schema import Field
from mrm_description.robot_spec import load_robot

RECORDER_FIELDS = {
    "out": Field("str", default="", doc="bag directory to create (must not exist)"),
    "threaded": Field("bool", default=True, doc="write on a background thread (callbacks only enqueue)"),
    "queue_depth": Field("int", default=2000, low=1, high=1_000_000,
                         doc="reader history depth per topic (deeper than the contract's 10, which QoS "
                             "matching allows: a busy recorder then never loses a message)"),
}

_TYPES = {
    "sensor_msgs/msg/JointState": ("sensor_msgs.msg", "JointState"),
    "geometry_msgs/msg/WrenchStamped": ("geometry_msgs.msg", "WrenchStamped"),
    "geometry_msgs/msg/PointStamped": ("geometry_msgs.msg", "PointStamped"),
    "trajectory_msgs/msg/JointTrajectory": ("trajectory_msgs.msg", "JointTrajectory"),
    "std_msgs/msg/Float64MultiArray": ("std_msgs.msg", "Float64MultiArray"),
    "std_msgs/msg/Bool": ("std_msgs.msg", "Bool"),
    "std_msgs/msg/String": ("std_msgs.msg", "String"),
    "diagnostic_msgs/msg/DiagnosticArray": ("diagnostic_msgs.msg", "DiagnosticArray"),
    "rosgraph_msgs/msg/Clock": ("rosgraph_msgs.msg", "Clock"),
}


def msg_class(msgtype: str):
    """The rclpy message class of a ``pkg/msg/Type`` name."""
    import importlib

    mod, name = _TYPES[msgtype]
    return getattr(importlib.import_module(mod), name)


def topic_spec(info: T.TopicInfo) -> TopicSpec:
    """BagWriter topic with the contract QoS."""
    qos = "transient_local" if info.qos.durability == "transient_local" else "default"
    return TopicSpec(info.name, info.msgtype, qos, info.qos.depth)


class Recorder(MrmNode):
    """Records every contract topic of the run (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("recorder")
        p = declare_common(self, RECORDER_FIELDS)
        if not p["out"]:
            raise ParameterError("out", "is required: the bag directory to create")
        sc = load_node_scenario(p)

        n = load_robot(sc.robot_path).n
        self.topics = T.contract_topics(n, lockstep=bool(p["lockstep"]), namespace=self.get_namespace())
        self.writer = BagWriter(Path(p["out"]), [topic_spec(t) for t in self.topics], threaded=p["threaded"])
        self.counts = {t.name: 0 for t in self.topics}
        self._closed = False
        self._sim_ns = 0
        self._subs: dict = {}
        self._lock = threading.Lock()  # DDS callbacks and the channel's reader threads both record
        self.lockstep = bool(p["lockstep"])
        self.channel = self._open_channel()
        # the live view's copy of the cycle messages (mrm launch --view), off the loop's path
        stamped = frozenset(t.name for t in self.topics if t.msgtype in HEADER_TYPES)
        self.relay = relay_from_env(stamped) if self.channel is not None else None
        for info in self.topics:
            if info.name in self.channel_topics:
                continue  # arrives over the recording channel, never from DDS
            def on_raw(data: bytes, name: str = info.name) -> None:
                self._record(name, time.time_ns(), data)
            qos = qos_profile(replace(info.qos, depth=max(info.qos.depth, p["queue_depth"])))
            self._subs[info.name] = self.create_subscription(msg_class(info.msgtype), info.name,
                                                             self.guard(on_raw), qos, raw=True)
        self.diag = Diagnostics(self, self.collect, p["diagnostics_period_s"])
        self.get_logger().info(f"recording {len(self.topics)} topics to {p['out']}")

    def _open_channel(self) -> ChannelServer | None:
        """The recording channel's server when the launcher set ``MRM_RECORD_CHANNEL`` (else None)."""
        name = os.environ.get(ENV_CHANNEL, "")
        known = {t.name for t in self.topics}
        self.channel_topics = channel_topics(os.environ.get(ENV_TOPICS)) & known if name else frozenset()
        self.announced: dict[str, int] = {}
        self.channel_errors: list[str] = []
        if not name:
            return None
        return ChannelServer(name, self.on_channel_message, self.on_channel_announce, self.on_channel_error)

    def _record(self, topic: str, wall_ns: int, data: bytes) -> None:
        """One message into the bag (from DDS or a channel reader thread): logged at ``wall_ns`` in real
        time; in lockstep at the run's own clock (the newest ``/clock`` received, 0 before the first), as
        rosbag2 records with ``use_sim_time``: the bag then spans the run's duration, not the wall time it took."""
        with self._lock:
            if topic == T.CLOCK.name:
                self.on_clock(data)
            self.writer.write(topic, self._sim_ns if self.lockstep else wall_ns, data)
            self.counts[topic] += 1

    def on_channel_message(self, topic: str, log_ns: int, data: bytes) -> None:
        """A message from the recording channel (reader thread), logged at its publish time in real time."""
        if topic not in self.counts:
            self.on_channel_error(f"recording channel: message on {topic}, not a topic of this bag")
            return
        self._record(topic, log_ns, data)
        if self.relay is not None:
            self.relay.forward(topic, log_ns, data)

    def on_channel_announce(self, topic: str) -> None:
        with self._lock:
            self.announced[topic] = self.announced.get(topic, 0) + 1

    def on_channel_error(self, text: str) -> None:
        self.channel_errors.append(text)
        self.get_logger().error(text)

    def on_clock(self, data: bytes) -> None:
        sec, nsec = struct.unpack_from("<iI", data, 4)  # rosgraph_msgs/Clock: CDR header, then builtin Time
        self._sim_ns = max(self._sim_ns, sec * 1_000_000_000 + nsec)

    def collect(self):
        err = self.writer.error if hasattr(self.writer, "error") else None
        kv = {"messages": str(sum(self.counts.values())), "bag": str(self.writer.path)}
        kv.update({f"count_{k.strip('/').replace('/', '.')}": str(v) for k, v in self.counts.items()})
        # matched publishers per topic: launchers gate on these before enabling a run
        kv.update({f"matched_{k.strip('/').replace('/', '.')}": str(s.get_publisher_count())
                   for k, s in self._subs.items()})
        # over the recording channel a publisher "matches" when its process announced the topic
        kv.update({f"matched_{k.strip('/').replace('/', '.')}": str(self.announced.get(k, 0))
                   for k in self.channel_topics})
        if self.channel is not None:
            kv["channel_connections"] = str(self.channel.connections)
            if self.channel_errors:
                kv["channel_error"] = self.channel_errors[-1]
        if self.relay is not None:
            kv.update(view_relay_forwarded=str(self.relay.forwarded), view_relay_dropped=str(self.relay.dropped))
        if err:
            return ERROR, f"bag write failed: {err}", kv
        return OK, "recording", kv

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            if self.channel is not None:
                self.channel.close()  # the graph's processes closed their streams before the recorder stops
            if self.relay is not None:
                self.relay.close()
            self.writer.close()
            self.get_logger().info(f"bag finalised: {self.writer.path} ({sum(self.counts.values())} messages)")


def main(args: list[str] | None = None) -> None:
    """``ros2 run mrm_control recorder --ros-args -p out:=BAG``."""
    sys.exit(run_node(Recorder, args, "recorder"))


if __name__ == "__main__":
    main()
