"""A rogue rclpy node (issue 14): copies each joint_states stamp into joint_1/effort_command with
effort 1e9 (or NaN with --nan). Runs until SIGINT/SIGTERM; prints ``ROGUE sent=N``."""

from __future__ import annotations

import math
import signal
import sys

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mrm_common import topics as T
from mrm_common.ros.qos import topic_qos

effort = math.nan if "--nan" in sys.argv else 1e9
rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
node = Node("rogue")
pub = node.create_publisher(JointState, T.EFFORT_COMMAND.for_joint(1).name, topic_qos(T.EFFORT_COMMAND))
sent = [0]


def on_js(m: JointState) -> None:
    pub.publish(JointState(header=m.header, name=["joint_1"], effort=[effort]))
    sent[0] += 1


node.create_subscription(JointState, T.JOINT_STATES.name, on_js, topic_qos(T.JOINT_STATES))
stop = [False]
signal.signal(signal.SIGINT, lambda *_: stop.__setitem__(0, True))
signal.signal(signal.SIGTERM, lambda *_: stop.__setitem__(0, True))
while not stop[0]:
    rclpy.spin_once(node, timeout_sec=0.05)
print(f"ROGUE sent={sent[0]}", flush=True)
node.destroy_node()
rclpy.try_shutdown()
