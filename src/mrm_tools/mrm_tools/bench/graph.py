"""``mrm bench`` section ``graph``: the real-time node graph at 500 Hz and 1 kHz.

Per rate: achieved rate, sensor → command latency p50/p99/p99.9 (bridge side: publish of
joint_states(k) → receipt of every player's command for k), missed cycles, CPU per node
(from /proc). Each run is a separate graph in a private network namespace. Pass targets:
500 Hz with p99 < 2 ms and < 0.5 % missed; goal 1 kHz with p99 < 1 ms.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile

from mrm_tools.graph_procs import graph_env, in_netns, netns_permitted

CASES = (("500 Hz", "rate500", 2.0), ("1 kHz", "nominal", 1.0))
RT_PRIORITY = 20
"""SCHED_FIFO priority of the second row per rate (where permitted): what a real-time kernel
setting buys on a busy machine; the first row is plain scheduling."""


def run_graph(scenario: str, seconds: float, record: bool = False, rt_priority: int = 0) -> dict:
    """One real-time graph measurement (see :mod:`mrm_tools.bench.graph_bench_node`)."""
    import os

    load = os.getloadavg()[0]
    out = tempfile.mkdtemp(prefix="mrm_bench_graph_")
    argv = [sys.executable, "-m", "mrm_tools.bench.graph_bench_node", scenario, str(seconds), "1" if record else "0",
            out, str(rt_priority)]
    env = graph_env(None)
    if netns_permitted():
        argv, env["MRM_IN_NETNS"] = in_netns(argv), "1"
    cp = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120 + 3 * seconds)
    for line in reversed(cp.stdout.splitlines()):
        if line.startswith("RESULT "):
            return {**json.loads(line[7:]), "load_1min": load}
    raise RuntimeError(f"graph benchmark failed (exit {cp.returncode}): {cp.stdout[-1500:]} {cp.stderr[-1500:]}")


def row(section: str, case: str, target_p99_ms: float, r: dict) -> dict:
    s = r["stats"]
    cycles = max(1, int(s.get("cycles", 0)))
    missed = int(s.get("missed_cycles", 0))
    rate = s.get("rate_hz", float("nan"))
    achieved = (cycles - missed) / s["wall_s"] if s.get("wall_s") else float("nan")
    missed_pct = 100.0 * missed / cycles
    p99 = s.get("latency_p99_us", float("nan"))
    out = {"section": section, "case": case, "rate_hz": rate, "achieved_hz": achieved,
           "p50_us": s.get("latency_p50_us", float("nan")), "p99_us": p99,
           "p99.9_us": s.get("latency_p999_us", float("nan")), "missed_%": missed_pct}
    for node, pct in sorted(r["cpu_percent"].items()):
        out[f"cpu_{node.replace('_controller', '').replace('intention_', '')}_%"] = pct
    out["load_1min"] = r.get("load_1min", float("nan"))  # the machine's load when measured (2 cores here)
    ok = p99 < target_p99_ms * 1000.0 and missed_pct < 0.5
    out["note"] = f"{'PASS' if ok else 'FAIL'} (p99 < {target_p99_ms:g} ms, < 0.5 % missed)"
    return out


def rt_permitted() -> bool:
    import os

    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except (OSError, AttributeError):
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True


def run(quick: bool = False) -> list[dict]:
    seconds = 3.0 if quick else 10.0
    rows = []
    prios = [0] + ([RT_PRIORITY] if rt_permitted() else [])
    for case, scenario, target in CASES:
        for prio in prios:
            label = f"{case}, {'SCHED_FIFO ' + str(prio) if prio else 'normal scheduling'}"
            rows.append(row("graph", label, target, run_graph(scenario, seconds, rt_priority=prio)))
    return rows
