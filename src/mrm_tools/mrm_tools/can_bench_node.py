"""The rclpy side of ``mrm can-bench``: start the CAN graph, gate on readiness, enable, wait, stop.

Moved out of :mod:`mrm_tools.commands.can_bench` so the command module stays ROS-free; this
runs in the launcher process (inside the private network namespace).
"""

from __future__ import annotations

import json
import os
import signal
import time
from dataclasses import asdict

import yaml

from mrm_common import topics as T
from mrm_tools.commands.can_bench import BRIDGE, EMULATOR, can_graph_class
from mrm_control.factory import make_players
from mrm_description.robot_spec import load_robot
from mrm_tools.graph_procs import LaunchError
from mrm_tools.launcher import plan_scenario
from mrm_tools.operator_node import OperatorNode
from mrm_tools.run_guard import RunGuard, watch_run
from mrm_tools.run_info import make_run_info, run_info_yaml

RECORDER_MUST_MATCH = ("mrm.joint_states", "mrm.wrench", "mrm.human.intention_true", "mrm.human.force_true")


def run_can_plan(plan, params: dict) -> int:
    """Start, gate, enable, wait for can_bridge to finish, stop (``plan``: a ``launcher.LaunchPlan``). Exit code."""
    import rclpy



    sc = plan_scenario(plan)
    robot = load_robot(sc.robot_path)
    players = make_players(sc, robot, plan.lockstep)
    graph = can_graph_class()(plan, robot.n, params,
                              neighbours={p.joint_index: tuple(p.neighbours) for p in players})
    info = make_run_info(sc, players, "can-bench-lockstep" if plan.lockstep else "can-bench-realtime",
                         {"parameters": yaml.safe_load(graph.params.read_text()),
                          "ros_domain_id": graph.env["ROS_DOMAIN_ID"], "network": "localhost"})
    os.environ.update({k: graph.env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                                                  "FASTRTPS_DEFAULT_PROFILES_FILE") if k in graph.env})
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    op = OperatorNode("mrm_can_bench", namespace=plan.namespace)
    stop = {"sig": False}
    signal.signal(signal.SIGINT, lambda *_: stop.__setitem__("sig", True))
    signal.signal(signal.SIGTERM, lambda *_: stop.__setitem__("sig", True))
    summary: dict = {"plan": asdict(plan), "can_params": params, "domain_id": graph.env["ROS_DOMAIN_ID"]}
    code = 0
    t0 = time.monotonic()
    try:
        graph.start_all()
        op.publish_run_info(run_info_yaml(info))
        nodes, subs, pubs = graph.expected({p.joint_index: tuple(p.neighbours) for p in players})
        missing: list[str] = []

        def ready() -> bool:
            nonlocal missing
            missing = op.graph_ready(nodes, subs, pubs)
            return not missing or stop["sig"] or any(p.poll() is not None for p in graph.procs.values())

        op.spin_for(plan.ready_timeout_s, ready)
        dead = {k: p.poll() for k, p in graph.procs.items() if p.poll() is not None}
        if dead:
            raise LaunchError(f"node(s) exited during start-up: {dead}")
        if missing and not stop["sig"]:
            raise LaunchError(f"graph not ready after {plan.ready_timeout_s:g} s: {'; '.join(missing)}")
        op.spin_for(0.5)
        # DDS readers of joint_states, from the description: one per process that reads it (composed: one shared
        # take; the recorder none when it records over the channel)
        n_readers = graph.desc.dds_subscribers().get(T.JOINT_STATES.name, 0)

        def matched() -> bool:
            """can_bridge's own view: its writers and readers matched (the gate above sees the graph only)."""
            d = op.diagnostics.get(BRIDGE)
            if d is None or int(d[3].get("matched_joint_states_readers", "0")) < n_readers:
                return False
            if any(int(c) < 1 for c in d[3].get("matched_effort_command_writers", "0").split(",")):
                return False
            rec = op.diagnostics.get("recorder")
            if not plan.record:
                return True
            if rec is None or int(rec[3].get("count_mrm.robot_description", "0")) < 1:
                return False
            # the recorder itself matched the emulator's ground truth and the bridge's outputs
            return all(int(rec[3].get(f"matched_{t}", "0")) >= 1 for t in RECORDER_MUST_MATCH)

        if not op.spin_for(20.0, matched):
            print("[mrm can-bench] warning: can_bridge has not matched every reader/writer yet", flush=True)
        summary["ready_s"] = time.monotonic() - t0
        print(f"[mrm can-bench] graph up in {summary['ready_s']:.1f} s: enabling", flush=True)
        op.estop(False)
        op.enable(True)
        bridge = graph.procs[graph.bridge_process]
        t_run = time.monotonic()

        def step() -> None:
            op.spin_for(0.2)
            graph.sample_cpu()

        code = watch_run(step, lambda: bridge.poll() is not None, lambda: op.latest_values(BRIDGE),
                         lambda: graph.ended(but=(graph.bridge_process,)),
                         lambda: bool(stop["sig"]), None if plan.lockstep else RunGuard(), "mrm can-bench")
        summary["run_s"] = time.monotonic() - t_run
        if bridge.poll() is not None:
            code = code or bridge.poll() or 0
            op.spin_for(1.0)  # the recorder takes the last messages, the emulator its last diagnostics
        summary["diagnostics"] = {k: {"level": v[1], "message": v[2], "values": v[3]}
                                  for k, v in op.diagnostics.items() if k in (BRIDGE, EMULATOR)}
        if stop["sig"]:
            print("[mrm can-bench] interrupted: stopping the graph", flush=True)
    except LaunchError as exc:
        print(f"[mrm can-bench] error: {exc}", flush=True)
        code = 2
    finally:
        summary["exit_codes"] = graph.stop_all()
        summary["bridge_process"] = graph.bridge_process   # can_bridge's process (control_graph when composed)
        summary["cpu_s"] = graph.cpu
        summary["exit_code"] = code
        (plan.out / "can_bench.json").write_text(json.dumps(summary, indent=1, default=str))
        op.destroy_node()
        rclpy.try_shutdown()
    return code


