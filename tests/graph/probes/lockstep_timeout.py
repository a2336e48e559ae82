"""Probe: a lockstep graph whose controller dies mid-run: the bridge must stop the run with an
error (exit code 3) after lockstep_timeout_s instead of stepping. Args: SCENARIO."""

from __future__ import annotations

import signal
import sys
import time

from probe_util import result, session, wait_diag

with session(sys.argv[1], lockstep=True, duration=60.0, bridge={"lockstep_timeout_s": 1.0}) as g:
    op = g.op
    g.enable()
    d = wait_diag(op, "sim_bridge", lambda d: int(d[3].get("cycle", -1)) > 50, 20.0)
    out = {"ran": d is not None}
    victim = g.graph.procs["joint_1_controller"]
    victim.signal(signal.SIGKILL)
    t_kill = time.monotonic()
    bridge = g.graph.procs["sim_bridge"]
    op.spin_for(10.0, lambda: bridge.poll() is not None)
    out["bridge_exit_code"] = bridge.poll()
    out["stopped_after_s"] = time.monotonic() - t_kill
    last = [dd for dd in op.diag_log if dd[1] == "sim_bridge"][-1]
    out["last_level"] = last[2]
    out["cycle_at_stop"] = int(last[4].get("cycle", -1))
    out["log"] = [ln for ln in bridge.lines if "timeout" in ln]
result(out)
