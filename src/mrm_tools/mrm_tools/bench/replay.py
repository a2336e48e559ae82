"""``mrm bench`` section ``replay``: timing of ``mrm replay`` against the recording.

A 1 kHz lockstep bag (nominal, 2 s; 1 s with ``quick``) is replayed at ×1, ×1 with
``--realtime`` (also with the subscriber on SCHED_FIFO, so what is measured is the replay,
not the subscriber's scheduling) and ×10 inside a private network namespace, with a
subscriber (:mod:`mrm_tools.nodes.replay_probe`) in its own process. Rows:

* ``publish − due``: when ``publish`` was called vs the bag time mapped through the rate
  (every message, all topics);
* ``subscriber timing``: for ``joint_states``, (receive − first receive) − (t_k − t_0)/rate,
  minus its median (a constant transport delay is not a timing error);
* ``transport``: received − source timestamp of the middleware (same clock).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from mrm_tools.graph_procs import graph_env, in_netns, netns_permitted
from mrm_tools.sim_recorder import record_lockstep_bag

PROBE_TOPICS = ["/clock:rosgraph_msgs/msg/Clock", "/mrm/joint_states:sensor_msgs/msg/JointState",
                "/mrm/wrench:geometry_msgs/msg/WrenchStamped"]


def replay_once(bag: Path, rate: float, realtime: bool, work: Path, rt_probe: bool = False) -> tuple[dict, list]:
    """One replay with a subscriber, in a private network namespace; (publisher stats, probe messages).

    ``realtime``: the replay asks for SCHED_FIFO; ``rt_probe``: the subscriber runs under ``chrt -f 10``.
    """
    tag = f"x{rate:g}{'_rt' if realtime else ''}{'_rtp' if rt_probe else ''}"
    probe_out, stats_out = work / f"probe_{tag}.json", work / f"stats_{tag}.json"
    py = sys.executable
    probe = " ".join((["chrt", "-f", "10"] if rt_probe and shutil.which("chrt") else []) +
                     [py, "-m", "mrm_tools.nodes.replay_probe", str(probe_out), *PROBE_TOPICS, "--idle", "1.5"])
    replay = " ".join([py, "-m", "mrm_tools.cli", "replay", str(bag), "--rate", str(rate), "--delay", "0.5",
                       "--wait-for", "/mrm/joint_states,/clock",
                       "--stats-json", str(stats_out)] + (["--realtime"] if realtime else []))
    script = f"{probe} & {replay} > {work / (tag + '.log')} 2>&1; wait"
    argv = ["bash", "-c", script]
    env = graph_env()
    if netns_permitted():
        argv = in_netns(argv)
        env["MRM_IN_NETNS"] = "1"
    subprocess.run(argv, env=env, timeout=120, check=True)
    return json.loads(stats_out.read_text()), json.loads(probe_out.read_text())["messages"]


def subscriber_rows(msgs: list, rate: float, case: str) -> list[dict]:
    rows = [m for m in msgs if m[0] == "/mrm/joint_states"]
    if len(rows) < 2:
        return [{"section": "replay", "case": f"{case}: subscriber timing", "note": "nothing received"}]
    recv = np.array([m[1] for m in rows], dtype=float)
    stamp = np.array([m[2] for m in rows], dtype=float)
    src = np.array([m[3] for m in rows], dtype=float)
    off = ((recv - recv[0]) - (stamp - stamp[0]) / rate) * 1e-6
    dev = np.abs(off - np.median(off))
    lat = (recv - src) * 1e-6
    return [
        {"section": "replay", "case": f"{case}: subscriber timing", "p50_ms": float(np.percentile(dev, 50)),
         "p99_ms": float(np.percentile(dev, 99)), "max_ms": float(dev.max()), "msgs": len(rows),
         "note": "joint_states, |offset − median| vs the recording"},
        {"section": "replay", "case": f"{case}: transport", "p50_ms": float(np.percentile(lat, 50)),
         "p99_ms": float(np.percentile(lat, 99)), "max_ms": float(lat.max()), "msgs": len(rows),
         "note": "received − source timestamp"},
    ]


def run(quick: bool = False) -> list[dict]:
    """Rows for ``mrm bench`` (see module docstring)."""
    out: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="mrm_bench_replay_") as tmp:
        work = Path(tmp)
        bag = record_lockstep_bag(work / "bag", "nominal", 1.0 if quick else 2.0)
        for rate, realtime, rt_probe in ((1.0, False, False), (1.0, True, False), (1.0, True, True),
                                         (10.0, False, False)):
            case = f"×{rate:g}" + (" --realtime" if realtime else "") + (" (subscriber SCHED_FIFO)" if rt_probe else "")
            try:
                stats, msgs = replay_once(bag, rate, realtime, work, rt_probe)
            except (subprocess.SubprocessError, OSError, ValueError) as exc:
                out.append({"section": "replay", "case": case, "note": f"failed: {exc}"})
                continue
            o = stats["offset_ms"]
            out.append({"section": "replay", "case": f"{case}: publish − due", "p50_ms": o["p50"], "p99_ms": o["p99"],
                        "max_ms": o["max"], "msgs": sum(stats["counts"].values()),
                        "note": f"{stats['bag_span_s']:.2f} s of bag in {stats['wall_s']:.2f} s"})
            out += subscriber_rows(msgs, rate, case)
    return out
