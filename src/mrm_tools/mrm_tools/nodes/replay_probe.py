"""Subscriber probe for the replay tests and benchmark: records what arrives, when (its own process).

    python -m mrm_tools.nodes.replay_probe OUT.json TOPIC:TYPE[:latched] ... [--idle S] [--max-wait S]

Subscribes raw (no deserialization) with the default QoS (or transient-local depth 1
for ``:latched``), and writes ``{"ready_ns", "messages": [[topic, received_ns, stamp_ns, source_ns], ...]}``
(received/source timestamps from the middleware, system clock) where ``stamp_ns`` is read from the first 8 bytes after the CDR
header (the header stamp of stamped types, the time of rosgraph_msgs/Clock).
Stops after ``--idle`` seconds without messages (once something arrived) or ``--max-wait``.
Writes ``OUT.json.ready`` when its subscriptions exist.
"""

from __future__ import annotations

import importlib
import json
import struct
import sys
import time


def main(argv: list[str]) -> int:
    out = argv[0]
    idle, max_wait = 1.0, 30.0
    specs = []
    it = iter(argv[1:])
    for a in it:
        if a == "--idle":
            idle = float(next(it))
        elif a == "--max-wait":
            max_wait = float(next(it))
        else:
            specs.append(a.split(":"))
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    rclpy.init()
    node = rclpy.create_node("replay_probe")
    got: list[list] = []

    def make_cb(topic: str):
        def cb(data: bytes, info) -> None:
            sec, nsec = struct.unpack_from("<iI", data, 4)
            got.append([topic, int(info["received_timestamp"]), sec * 1_000_000_000 + nsec,
                        int(info["source_timestamp"])])
        return cb

    for spec in specs:
        topic, msgtype = spec[0], spec[1]
        pkg, _, name = msgtype.split("/")
        cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
        latched = len(spec) > 2 and spec[2] == "latched"
        qos = QoSProfile(depth=1 if latched else 1000, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        node.create_subscription(cls, topic, make_cb(topic), qos, raw=True)
    ready = time.monotonic_ns()
    open(out + ".ready", "w").write(str(ready))
    start = time.monotonic()
    last_count, last_change = 0, time.monotonic()
    while time.monotonic() - start < max_wait:
        rclpy.spin_once(node, timeout_sec=0.05)
        if len(got) != last_count:
            last_count, last_change = len(got), time.monotonic()
        elif got and time.monotonic() - last_change > idle:
            break
    with open(out, "w") as f:
        json.dump({"ready_ns": ready, "messages": got}, f)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
