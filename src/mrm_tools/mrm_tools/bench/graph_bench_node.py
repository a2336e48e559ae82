"""Inner part of the graph benchmarks (runs inside the private namespace; uses rclpy).

``python -m mrm_tools.bench.graph_bench_node SCENARIO SECONDS RECORD OUT [RT_PRIORITY]`` runs the real-time
graph, measures from the bridge's statistics (sensor → command latency: publish of
joint_states(k) → receipt of every command for k; missed cycles; achieved rate) and CPU per
node from /proc over the measured window, and prints ``RESULT {json}``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from mrm_tools.launcher import LaunchPlan
from mrm_tools.launcher_node import GraphSession


def measure(scenario: str, seconds: float, record: bool, out: str, rt_priority: int = 0) -> dict:
    stats = Path(out) / "bridge_stats.json"
    plan = LaunchPlan(scenario=scenario, out_dir=out, lockstep=False, record=record, duration=seconds + 1.0,
                      echo=False, bridge_params={"stats_file": str(stats), "command_lifetime_s": 1.0},
                      rt_priority=rt_priority)
    with GraphSession(plan) as g:
        g.enable()
        bridge = g.graph.procs[g.graph.bridge_process]
        cpu0, t0 = g.cpu_snapshot(), time.monotonic()
        g.operator.spin_for(seconds + 0.5, lambda: bridge.poll() is not None)
        cpu1, t1 = g.cpu_snapshot(), time.monotonic()
        g.operator.spin_for(5.0, lambda: bridge.poll() is not None)
    cpu = {k: 100.0 * (cpu1[k] - cpu0[k]) / (t1 - t0) for k in cpu0 if k in cpu1}
    if "sim_bridge" not in cpu1:  # the bridge ended inside the window: use its full-run share
        cpu.pop("sim_bridge", None)
    s = json.loads(stats.read_text()) if stats.is_file() else {}
    return {"stats": s, "cpu_percent": cpu, "wall_s": t1 - t0}


if __name__ == "__main__":
    scenario, seconds, record, out = sys.argv[1], float(sys.argv[2]), sys.argv[3] == "1", sys.argv[4]
    prio = int(sys.argv[5]) if len(sys.argv) > 5 else 0
    print("RESULT " + json.dumps(measure(scenario, seconds, record, out, prio)), flush=True)
