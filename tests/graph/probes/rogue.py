"""Probe (issue 14): a lockstep run with a rogue publisher on joint_1/effort_command.
Args: SCENARIO OUT DURATION. Reports the bridge's authority diagnostics and the rogue's count."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from probe_util import result, session, tail_logs, wait_diag

scenario, out, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
res: dict = {}
with session(scenario, lockstep=True, record=True, duration=duration, out=out, rt_priority=0) as g:
    rogue = subprocess.Popen([sys.executable, str(Path(__file__).with_name("rogue_publisher.py"))], env=g.graph.env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    seen = wait_diag(g.op, "sim_bridge", lambda d: "joint_1_foreign_publishers" in d[3], 20.0)
    res["seen_before_enable"] = seen is not None
    g.enable()
    bridge = g.graph.procs["sim_bridge"]
    t0 = time.monotonic()
    last = None
    while bridge.poll() is None and time.monotonic() - t0 < 120:
        g.op.spin_for(0.2)
        d = g.op.diagnostics.get("sim_bridge")
        last = d or last
    g.op.spin_for(0.5)
    res["bridge_exit"] = bridge.poll()
    rogue.terminate()
    res["rogue_output"] = rogue.communicate(timeout=10)[0].strip().splitlines()[-1:]
    res["bridge"] = {"level": last[1], "message": last[2], "values": last[3]} if last else None
    if res["bridge_exit"] != 0:  # say where the run stopped: every node's last status and log tail
        res["nodes"] = {k: {"message": v[2], **{f: v[3].get(f) for f in ("cycles", "rate_hz", "dropped_total")}}
                        for k, v in g.op.diagnostics.items() if k != "sim_bridge"}
        res["logs"] = tail_logs(Path(out), 12)
result(res)
