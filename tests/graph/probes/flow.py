"""Probe: start the real-time graph and measure, from an independent node, every contract
topic's rate, type and QoS (publishers' info). Args: SCENARIO SECONDS [lockstep]."""

from __future__ import annotations

import sys
import time

import rclpy

from mrm_common import topics as T
from mrm_common.ros.qos import topic_qos
from mrm_control.nodes.recorder import msg_class
from probe_util import result, session

scenario, seconds = sys.argv[1], float(sys.argv[2])
lockstep = len(sys.argv) > 3 and sys.argv[3] == "lockstep"
with session(scenario, lockstep=lockstep, record=True, duration=60.0 if not lockstep else seconds + 1.0) as g:
    probe = rclpy.create_node("graph_probe")
    topics = T.contract_topics(g.robot.n, lockstep=lockstep)
    counts = {t.name: 0 for t in topics}
    first: dict[str, float] = {}
    for t in topics:
        def cb(_data, name=t.name):
            counts[name] += 1
            first.setdefault(name, time.monotonic())
        probe.create_subscription(msg_class(t.msgtype), t.name, cb, topic_qos(t), raw=True)
    ex = rclpy.executors.SingleThreadedExecutor()
    ex.add_node(probe)
    ex.add_node(g.op)
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    g.enable()
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    base = dict(counts)
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        ex.spin_once(timeout_sec=0.02)
    dt = time.monotonic() - t0
    rates = {k: (counts[k] - base[k]) / dt for k in counts}
    pubs = {}
    for t in topics:
        pubs[t.name] = [{"node": i.node_name, "type": i.topic_type, "reliability": int(i.qos_profile.reliability),
                         "durability": int(i.qos_profile.durability), "depth": int(i.qos_profile.depth)}
                        for i in probe.get_publishers_info_by_topic(t.name)]
    ex.remove_node(probe)
    ex.remove_node(g.op)
    probe.destroy_node()
    result({"rate_hz": g.scenario.rate_hz, "n": g.robot.n, "rates": rates, "totals": counts, "publishers": pubs,
            "expected": {t.name: {"type": t.msgtype, "reliability": t.qos.reliability, "durability": t.qos.durability,
                                  "depth": t.qos.depth} for t in topics},
            "bridge_diag": g.op.diagnostics.get("sim_bridge", (0, 0, "", {}))[3]})
