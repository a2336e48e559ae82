"""One load-test run (inner part of ``mrm bench --only realtime`` and of the suite's short version).

``python -m mrm_tools.bench.realtime_run SPEC.json`` inside a private network namespace: starts
``hogs`` normal-priority CPU hogs (``while True: pass``), an rclpy observer of ``joint_states``
(:mod:`mrm_tools.bench.observer_node`) if ``observer``, runs the graph (``mrm launch``'s plan:
composed or one process per node, recorder on), then prints ``RESULT {json}``: missed/held
cycles and latency percentiles (the bridge's stats file), CPU per process and per node, bag
completeness (:mod:`mrm_tools.bag_completeness`), the safety states the bridge reported, the
observer's rate and the scenario metrics from the bag. With ``view``, also ``mrm launch --view``
and a Foxglove client on it (:mod:`mrm_tools.bench.view_client`): the rates the person watching gets.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from mrm_common import topics as T
from mrm_common.bag import read_bag
from mrm_tools.bag_series import series_from_bag
from mrm_tools.commands.launch import completeness
from mrm_tools.launcher import BAG_DIR, LaunchPlan, launch, plan_scenario
from mrm_tools.bench.view_client import ViewCount, watch
from mrm_tools.metrics import compute_metrics

HOG = "while True: pass"
SAFETY_STOPS = ("compliant_stop", "estop", "damping")


@dataclass
class RealtimeSpec:
    """One load-test case. ``hogs``: CPU hogs (one per core = ``os.cpu_count()``); ``out``: run folder."""

    scenario: str
    duration: float
    out: str
    composed: bool = True
    hogs: int = 0
    observer: bool = False
    rt_priority: int = 20
    domain_id: int = 0
    view: bool = False
    """Also the live view (``mrm launch --view``) with a Foxglove client attached."""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def safety_states(bag: Path, bridge: str = "sim_bridge") -> dict:
    """Supervisor states and stale joints the bridge reported on /diagnostics during the run."""
    states: list[str] = []
    stale: set[str] = set()
    for m in read_bag(bag, [T.DIAGNOSTICS.name]):
        for s in m.message.status:
            if s.name != bridge:
                continue
            kv = {v.key: v.value for v in s.values}
            st = kv.get("supervisor_state")
            if st and (not states or states[-1] != st):
                states.append(st)
            if kv.get("stale_joints"):
                stale.add(kv["stale_joints"])
    stops = [s for s in states if any(s.startswith(x) for x in SAFETY_STOPS)]
    return {"supervisor_states": states, "stale_joints": sorted(stale), "safety_stops": len(stops) + len(stale)}


def run(spec: RealtimeSpec) -> dict:
    out = Path(spec.out)
    out.mkdir(parents=True, exist_ok=True)
    stats = out / "bridge_stats.json"
    plan = LaunchPlan(scenario=spec.scenario, out_dir=str(out.resolve()), duration=spec.duration, network=True,
                      domain_id=spec.domain_id, rt_priority=spec.rt_priority, composed=spec.composed, echo=False,
                      bridge_params={"stats_file": str(stats)}, view_port=_free_port() if spec.view else 0)
    sc = plan_scenario(plan)
    stop_view = threading.Event()
    watched: list[ViewCount] = []
    client = threading.Thread(target=lambda: watched.append(watch(plan.view_port, stop_view)), daemon=True)
    if spec.view:
        client.start()
    hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(spec.hogs)]
    obs = None
    if spec.observer:
        obs = subprocess.Popen([sys.executable, "-m", "mrm_tools.bench.observer_node", str(spec.duration + 90.0)],
                               stdout=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    try:
        code = launch(plan)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    wall = time.monotonic() - t0
    stop_view.set()
    if spec.view:
        client.join(10.0)
    observed = {}
    if obs is not None:
        obs.send_signal(signal.SIGINT)  # ends the observer's spin: it prints its result
        try:
            text, _ = obs.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            obs.kill()
            text, _ = obs.communicate()
        for line in reversed(text.splitlines()):
            if line.startswith("RESULT "):
                observed = json.loads(line[7:])
                break
    result: dict = {"spec": spec.__dict__, "exit_code": code, "wall_s": wall, "rate_hz": sc.rate_hz,
                    "observer": observed}
    if watched:
        result["view"] = {"hz": watched[0].rates_hz(), "error": watched[0].error,
                          "counts": {t: len(a) for t, a in watched[0].arrivals.items()}}
    if stats.is_file():
        result["bridge"] = json.loads(stats.read_text())
    launch_json = out / "launch.json"
    if launch_json.is_file():
        lj = json.loads(launch_json.read_text())
        run_s = lj.get("run_s") or float("nan")
        result["cpu_percent"] = {k: 100.0 * v / run_s for k, v in (lj.get("cpu_run_s") or {}).items()}
        result["run_s"] = run_s
    bag = out / BAG_DIR
    if (bag / "metadata.yaml").is_file():
        check = completeness(plan, sc)
        result["completeness"] = check.as_dict()
        run_s = result.get("run_s") or float("nan")
        result["callback_percent"] = {k: 100.0 * v / run_s for k, v in check.callback_s.items() if v}
        result["safety"] = safety_states(bag)
        result["metrics"] = compute_metrics(series_from_bag(bag))
    return result


def main(argv: list[str]) -> int:
    spec = RealtimeSpec(**json.loads(Path(argv[0]).read_text()))
    os.environ["MRM_IN_NETNS"] = os.environ.get("MRM_IN_NETNS", "1")
    print("RESULT " + json.dumps(run(spec), default=float), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
