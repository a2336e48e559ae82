"""Probe: `mrm launch SCENARIO --view` in real time with a Foxglove WebSocket client attached.
Args: OUT DURATION PORT. Prints RESULT with per-topic rates and content checks."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from fox_client import listen  # noqa: E402
from test_view_server import chain_position, quat_matrix  # noqa: E402

out, duration, port = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
mrm = str(Path(sys.executable).parent / "mrm")
proc = subprocess.Popen([mrm, "launch", "nominal", "--duration", str(duration), "--view", "--view-port", str(port),
                         "--out", out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
t0 = time.monotonic()
while time.monotonic() - t0 < 90:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
        break
    except OSError:
        time.sleep(0.3)
topics = {"/mrm/joint_states", "/mrm/wrench", "/tf", "/mrm/view/markers", "/mrm/robot_description", "/diagnostics"}
rx = listen(port, duration + 60, topics, until=lambda r: proc.poll() is not None)
log = proc.communicate(timeout=120)[0]
res = {"exit": proc.returncode, "channels": {t: [c["encoding"], c["schemaName"]] for t, c in rx.channels.items()},
       "counts": {t: len(v) for t, v in rx.messages.items()}, "rates": {}}
for t, msgs in rx.messages.items():
    stamps = sorted({m[0] for m in msgs})
    if len(stamps) > 10:   # rate in the run's own (header-stamp) time, over its active span
        res["rates"][t] = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9)
# content: transforms vs forward kinematics of the received q; arrow vs the received wrench (same stamp)
from mrm_sim.model import RobotModel  # noqa: E402
from mrm_sim.robot_spec import load_robot  # noqa: E402

model = RobotModel(load_robot("planar2"))
q_by = {m[0]: np.array(m[2].position) for m in rx.messages.get("/mrm/joint_states", [])}
f_by = {m[0]: np.array([m[2].wrench.force.x, m[2].wrench.force.y, m[2].wrench.force.z])
        for m in rx.messages.get("/mrm/wrench", [])}
tf_err = [float(np.max(np.abs(chain_position(m[2]["transforms"], "tool0") - model.handle_position(q_by[m[0]]))))
          for m in rx.messages.get("/tf", []) if m[0] in q_by]
arrow_err = []
for t, _, upd in rx.messages.get("/mrm/view/markers", []):
    if t not in f_by:
        continue
    a = next(e for e in upd["entities"] if e["id"] == "force")["arrows"][0]
    o = a["pose"]["orientation"]
    d = quat_matrix(*(o.get(k, 0.0) for k in "xyzw"))[:, 0] * (a.get("shaft_length", 0) + a.get("head_length", 0)) / 0.02
    arrow_err.append(float(np.max(np.abs(d - f_by[t]))))
res.update(tf_checked=len(tf_err), tf_max_err=max(tf_err, default=None), arrow_checked=len(arrow_err),
           arrow_max_err=max(arrow_err, default=None), log_tail=log.splitlines()[-6:])
stats = Path(out) / "bridge_stats.json"
print("RESULT " + json.dumps(res), flush=True)
