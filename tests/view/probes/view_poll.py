"""Probe: the live view's node against a 1 kHz joint_states publisher and a latched robot_description.

A stand-in server counts what the view feeds it. Prints RESULT with per-topic feed rates."""

from __future__ import annotations

import json
import sys
import time
from collections import Counter

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from mrm_common.ros.node import make_executor
from mrm_tools.view.display import DisplayRate
from mrm_tools.view.live_node import ViewNode

DISPLAY_HZ = float(sys.argv[1]) if len(sys.argv) > 1 else 30.0
SECONDS = 3.0


class CountingServer:
    """What ViewNode needs of a ViewServer: a display rate, a scene and ``feed``."""

    port, frames, scene = 0, 0, None

    def __init__(self) -> None:
        self.rate = DisplayRate(DISPLAY_HZ)
        self.fed: Counter = Counter()

    def feed(self, topic, log_time_ns, data, msgtype=None, decimate=True):
        self.fed[topic] += 1
        return True


rclpy.init()
server = CountingServer()
view = ViewNode(server)
src = rclpy.create_node("source", namespace="/mrm")
js = src.create_publisher(JointState, "/mrm/joint_states", 10)
latched = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
desc = src.create_publisher(String, "/mrm/robot_description", latched)
msg = JointState(name=["joint_1", "joint_2"], position=[0.0, 0.0], velocity=[0.0, 0.0], effort=[0.0, 0.0])
sent = [0]


def tick() -> None:
    js.publish(msg)
    sent[0] += 1


src.create_timer(0.001, tick)
ex = make_executor()
ex.add_node(view)
ex.add_node(src)
t_end = time.monotonic() + 1.0
while time.monotonic() < t_end:  # discovery
    ex.spin_once(timeout_sec=0.05)
desc.publish(String(data="<robot name='r'/>"))
server.fed.clear()
s0, t0 = sent[0], time.monotonic()
while time.monotonic() - t0 < SECONDS:
    ex.spin_once(timeout_sec=0.05)
wall = time.monotonic() - t0
print("RESULT " + json.dumps({"display_hz": DISPLAY_HZ, "published_hz": (sent[0] - s0) / wall,
                              "fed_hz": {k: v / wall for k, v in server.fed.items()},
                              "fed": dict(server.fed)}), flush=True)
