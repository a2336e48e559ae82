"""``mrm bench`` section ``realtime``: the load test of the whole recorded real-time run.

``nominal`` (1 kHz) and ``rate500`` (500 Hz), 30 s each (``--quick``: 8 s), composed
(``mrm_bringup control_graph``) and one process per node, idle and under load (one
normal-priority CPU hog per core and an rclpy observer of ``joint_states``; composed, also with
the live view and a Foxglove client on it: ``view_hz``). Per run: missed
and held cycles, sensor → command latency p50/p99/p99.9, CPU per process (``/proc``) and per
node (callback thread time, composed), bag completeness against the publishers' counters,
safety stops, the observer's rate and the scenario's metrics from the bag. Each run is a
separate graph in its own private network namespace (:mod:`mrm_tools.bench.realtime_run`).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from dataclasses import asdict

from mrm_tools.bench.realtime_run import RealtimeSpec
from mrm_tools.graph_procs import graph_env, in_netns, netns_permitted

CASES = (("1 kHz", "nominal"), ("500 Hz", "rate500"))
LOADS = ((0, False, False), (-1, True, False), (-1, True, True))
"""(hogs, observer, view) per case: idle; a hog per core (-1) and the observer; the same with the live
view and a Foxglove client on it (composed only: the view is measured where it is the default)."""


def run_case(spec: RealtimeSpec, timeout_s: float | None = None) -> dict:
    """One load-test run in a private network namespace (RESULT of :mod:`mrm_tools.bench.realtime_run`)."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False, prefix="mrm_rt_") as f:
        json.dump(asdict(spec), f)
    argv = [sys.executable, "-m", "mrm_tools.bench.realtime_run", f.name]
    env = graph_env(spec.domain_id, network=True)
    if netns_permitted():
        argv, env["MRM_IN_NETNS"] = in_netns(argv), "1"
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    cp = subprocess.run(argv, env=env, capture_output=True, text=True,
                        timeout=timeout_s or 240 + 3 * spec.duration)
    os.unlink(f.name)
    for line in reversed(cp.stdout.splitlines()):
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"realtime run failed (exit {cp.returncode}): {cp.stdout[-1500:]} {cp.stderr[-1500:]}")


def row(case: str, r: dict) -> dict:
    spec = r["spec"]
    b = r.get("bridge", {})
    cycles = max(1, int(b.get("cycles", 0)))
    m = r.get("metrics", {})
    comp = r.get("completeness", {})
    out = {"section": "realtime", "case": case, "deployment": "composed" if spec["composed"] else "per-process",
           "load": f"{spec['hogs']} hog{'s' * (spec['hogs'] != 1)}{' + observer' if spec['observer'] else ''}"
                   f"{' + view' if spec.get('view') else ''}",
           "missed_%": 100.0 * int(b.get("missed_cycles", 0)) / cycles,
           "slipped_%": 100.0 * int(b.get("slipped_cycles", 0)) / cycles,
           "rtf": b.get("real_time_factor", float("nan")),
           "waited_%": 100.0 * int(b.get("waited_cycles", 0)) / cycles,
           "held_%": 100.0 * int(b.get("held_cycles", 0)) / cycles,
           "expired_%": 100.0 * int(b.get("expired_cycles", 0)) / cycles,
           "p50_us": b.get("latency_p50_us", float("nan")), "p99_us": b.get("latency_p99_us", float("nan")),
           "p99.9_us": b.get("latency_p999_us", float("nan")),
           "cpu_graph_%": sum(v for k, v in r.get("cpu_percent", {}).items() if k not in ("recorder", "mrm_view")),
           "cpu_recorder_%": r.get("cpu_percent", {}).get("recorder", float("nan")),
           "cpu_view_%": r.get("cpu_percent", {}).get("mrm_view", float("nan")),
           "bag_lost": comp.get("lost_cycle_messages", -1),
           "safety_stops": r.get("safety", {}).get("safety_stops", -1),
           "observer_hz": r.get("observer", {}).get("hz", float("nan")) if spec["observer"] else float("nan"),
           # the slowest of joint states, wrench, /tf and markers as the view's client received them
           "view_hz": min(r["view"]["hz"].values(), default=float("nan")) if r.get("view") else float("nan"),
           "track_rms_mrad": max(m.get("track_rms_mrad") or [float("nan")]),
           "force_rms_n": m.get("force_rms_n", float("nan")),
           "force_le_0.1N_%": 100.0 * m.get("force_comfort_fraction", float("nan"))}
    for node, pct in sorted(r.get("callback_percent", {}).items()):
        out[f"cb_{node.replace('_controller', '').replace('intention_', '')}_%"] = pct
    # real time holds when nothing was late: no tick missed, slipped or waited for, no command held or expired
    late = out["missed_%"] + out["slipped_%"] + out["waited_%"] + out["held_%"] + out["expired_%"]
    ok = out["safety_stops"] == 0 and out["bag_lost"] == 0 and late < 0.5
    out["note"] = ("PASS" if ok else "FAIL") + " (0 safety stops, 0 lost, missed+slipped+waited+held+expired < 0.5 %)"
    return out


def run(quick: bool = False) -> list[dict]:
    seconds = 8.0 if quick else 30.0
    cores = os.cpu_count() or 1
    rows = []
    for case, scenario in CASES:
        for composed in (True, False):
            for hogs, observer, view in LOADS:
                if view and not composed:
                    continue
                spec = RealtimeSpec(scenario, seconds, tempfile.mkdtemp(prefix="mrm_bench_rt_"), composed=composed,
                                    hogs=cores if hogs < 0 else hogs, observer=observer, domain_id=0, view=view)
                try:
                    rows.append(row(case, run_case(spec)))
                except (RuntimeError, subprocess.TimeoutExpired) as exc:
                    rows.append({"section": "realtime", "case": case, "note": f"FAILED: {str(exc)[:200]}"})
    return rows
