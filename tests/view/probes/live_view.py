"""Probe: the real-time graph of `mrm launch nominal --view` (composed, as `mrm launch` runs it; the inner launcher, ``run_plan``, with
``view_port``) with a Foxglove WebSocket client attached. Args: OUT DURATION PORT [noview] [scenario=NAME].
Prints RESULT with per-topic rates, content checks and the bridge's timing statistics."""

from __future__ import annotations

import json
import socket
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from fox_client import listen  # noqa: E402
from test_view_server import chain_position, quat_matrix  # noqa: E402

import threading  # noqa: E402

from mrm_tools.launcher import LaunchPlan  # noqa: E402
from mrm_tools.launcher_node import run_plan  # noqa: E402

out, duration, port = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
with_view = "noview" not in sys.argv[4:]
scenario = next((a.split("=", 1)[1] for a in sys.argv[4:] if a.startswith("scenario=")), "nominal")
stats_file = str(Path(out).resolve() / "bridge_stats.json")
plan = LaunchPlan(scenario=scenario, out_dir=out, duration=duration, echo=False, rt_priority=20, composed=True,
                  view_port=port if with_view else 0, bridge_params={"stats_file": stats_file})
done = threading.Event()
got: dict = {}


def client() -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120 and not done.is_set():
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            break
        except OSError:
            time.sleep(0.3)
    topics = {"/mrm/joint_states", "/mrm/wrench", "/tf", "/mrm/view/markers", "/mrm/robot_description", "/diagnostics"}
    got["rx"] = listen(port, duration + 150, topics, until=lambda r: done.is_set())


th = threading.Thread(target=client, daemon=True)
if with_view:
    th.start()
code = run_plan(plan)
done.set()
if with_view:
    th.join(30)
rx = got.get("rx")
if rx is None:
    from fox_client import Received  # noqa: E402
    rx = Received()
log = ""
res = {"exit": code, "channels": {t: [c["encoding"], c["schemaName"]] for t, c in rx.channels.items()},
       "counts": {t: len(v) for t, v in rx.messages.items()}, "rates": {}}
for t, msgs in rx.messages.items():
    stamps = sorted({m[0] for m in msgs})
    if len(stamps) > 10:   # rate in the run's own (header-stamp) time, over its active span
        res["rates"][t] = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9)
# content: transforms vs forward kinematics of the received q; arrow vs the received wrench (same stamp)
from mrm_description.model import RobotModel  # noqa: E402
from mrm_description.robot_spec import load_robot  # noqa: E402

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
for _t, _rx, arr in rx.messages.get("/diagnostics", []):   # the view's own last counters
    for st in arr.status:
        if st.name.endswith("mrm_view"):
            res["view_diagnostics"] = {kv.key: kv.value for kv in st.values}
        elif st.name.endswith("recorder"):
            res["recorder_diagnostics"] = {kv.key: kv.value for kv in st.values if not kv.key.startswith(("count_", "matched_"))}
rx_times = [m[1] for m in rx.messages.get("/mrm/joint_states", [])]
if len(rx_times) > 10:   # the client's own wall-clock rate of joint states (what a person watching sees)
    res["wall_rate_joint_states"] = (len(rx_times) - 1) / (rx_times[-1] - rx_times[0])
res["bridge_stats"] = json.loads(Path(stats_file).read_text()) if Path(stats_file).is_file() else None
print("RESULT " + json.dumps(res), flush=True)
