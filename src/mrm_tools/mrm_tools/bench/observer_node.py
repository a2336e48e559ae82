"""An independent rclpy observer of a running graph (the load test's outside subscriber).

``python -m mrm_tools.bench.observer_node SECONDS [TOPIC]``: a plain rclpy node (not an
MrmNode, EventsExecutor) subscribes ``TOPIC`` (default ``joint_states``) best-effort with depth
100, as a viewer would, once the topic is discovered, and prints ``RESULT {"hz": …, "count": …}``
for the messages of its window (first message to the last), at the end of SECONDS or on
SIGINT / SIGTERM.
"""

from __future__ import annotations

import json
import sys
import time
from mrm_common import topics as T


def main(argv: list[str]) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState


    seconds = float(argv[0])
    topic = argv[1] if len(argv) > 1 else T.JOINT_STATES.name
    rclpy.init()
    node = rclpy.create_node("mrm_bench_observer")
    count = [0]
    first: list[float] = []  # arrival time of the first message [s] (monotonic)
    last = [0.0]

    def cb(_data) -> None:
        now = time.monotonic()
        count[0] += 1
        last[0] = now
        if not first:
            first.append(now)

    node.create_subscription(JointState, topic, cb, QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT),
                             raw=True)
    ex = EventsExecutor()
    ex.add_node(node)
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end and rclpy.ok():
            ex.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # SIGINT / SIGTERM: the run is over, report what was seen
    n = count[0]
    span = (last[0] - first[0]) if n > 1 else 0.0
    print("RESULT " + json.dumps({"count": n, "span_s": span, "hz": (n - 1) / span if span > 0 else 0.0}), flush=True)
    try:
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
