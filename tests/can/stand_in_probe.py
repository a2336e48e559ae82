"""Stand-in players of joints 1, 2 for tests/can/test_nodes.py, in their own process.

They answer every joint_states, enable the bridge, optionally estop it, then SIGKILL it (pid given)
and print ``RESULT {json}``. The process ends with ``os._exit`` right after: rclpy's node teardown
while the DDS participant still handles a peer that vanished can crash (a segfault in destroy_node
was seen 1 in 7 runs when this lived in the pytest process, taking the whole test session with it).

usage: python stand_in_probe.py BRIDGE_PID {estop,timeout} LOG...
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

from mrm_common import topics
from mrm_common.ros.qos import topic_qos


def main() -> None:
    bridge_pid, mode, logs = int(sys.argv[1]), sys.argv[2], [Path(p) for p in sys.argv[3:]]
    rclpy.init()
    node = Node("can_test_player")
    cmd_pubs = [node.create_publisher(JointState, topics.EFFORT_COMMAND.for_joint(i).name, 10) for i in (1, 2)]
    enable = node.create_publisher(Bool, topics.ENABLE.name, topic_qos(topics.ENABLE))
    estop = node.create_publisher(Bool, topics.ESTOP.name, topic_qos(topics.ESTOP))
    got: list[JointState] = []

    def effort(m: JointState, i: int) -> float:
        return 0.5 - m.velocity[i] if mode == "estop" else 0.3

    def on_js(m: JointState) -> None:
        got.append(m)
        for i in range(2):
            c = JointState()
            c.header.stamp, c.name, c.effort = m.header.stamp, [f"joint_{i + 1}"], [effort(m, i)]
            cmd_pubs[i].publish(c)

    node.create_subscription(JointState, topics.JOINT_STATES.name, on_js, 10)

    def spin(seconds: float, until=lambda: False) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end and not until():
            rclpy.spin_once(node, timeout_sec=0.01)

    out: dict = {}
    # until the emulator has its bus open (its publisher exists) and the bridge listens to enable
    spin(45.0, lambda: node.count_publishers(topics.HUMAN_INTENTION_TRUE.name) >= 1
         and node.count_subscribers(topics.ENABLE.name) >= 1 and node.count_publishers(topics.JOINT_STATES.name) >= 1)
    out["graph_up"] = node.count_subscribers(topics.ENABLE.name) >= 1
    if out["graph_up"]:
        enable.publish(Bool(data=True))  # latched: the bridge starts the run when it sees it
        spin(30.0, lambda: len(got) >= 20)
        out["joint_states_before"] = len(got)
        spin(1.5)
        if mode == "estop":
            n_before = len(got)
            estop.publish(Bool(data=True))
            out["estop_wall"] = time.time()
            spin(0.5)
            out["joint_states_after_estop"] = len(got) - n_before
        os.kill(bridge_pid, signal.SIGKILL)  # the bridge dies without a word
        out["killed_wall"] = time.time()
        spin(0.5)
        enable.publish(Bool(data=False))
        spin(0.2)
    else:
        out["logs"] = "\n".join(p.read_text()[-1500:] for p in logs if p.is_file())
    print("RESULT " + json.dumps(out), flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
