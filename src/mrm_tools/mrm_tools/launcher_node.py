"""The launcher's rclpy side: :class:`GraphSession` (start, run_info, readiness gate, enable)
and :func:`run_plan`, the inner part of ``mrm launch`` (runs inside the private namespace)."""

from __future__ import annotations

import json
import os
import signal
import time
from dataclasses import asdict

import rclpy
import yaml

from mrm_tools.graph_procs import LaunchError, cpu_seconds
from mrm_tools.launcher import Graph, LaunchPlan, plan_scenario
from mrm_tools.operator_node import OperatorNode
from mrm_control.factory import make_players
from mrm_description.robot_spec import load_robot
from mrm_tools.run_info import make_run_info
from mrm_tools.run_info import run_info_yaml
from mrm_tools.run_guard import RunGuard, watch_run


WATCH_STEP_S = 0.1
"""How often the launcher looks at the running graph [s] (the bridge's exit, the progress guard, CPU
samples): the run's end is noticed within it."""


class GraphSession:
    """Start the graph, publish run_info and wait until it is ready (``with GraphSession(plan) as g:``).

    Used by :func:`run_plan`, the graph tests and the benchmarks. Inside, ``g.op`` is the
    operator node (enable, estop, diagnostics), ``g.graph`` the processes, ``g.scenario``
    the scenario the nodes loaded.
    """

    def __init__(self, plan: LaunchPlan, handle_signals: bool = False) -> None:
        self.plan = plan
        self.scenario = plan_scenario(plan)
        self.robot = load_robot(self.scenario.robot_path)
        self.players = make_players(self.scenario, self.robot, plan.lockstep)
        self.graph = Graph(plan, self.robot.n,
                           neighbours={p.joint_index: tuple(p.neighbours) for p in self.players})
        self.handle_signals = handle_signals
        self.stop_requested = False
        self.summary: dict = {"plan": asdict(plan), "domain_id": self.graph.env["ROS_DOMAIN_ID"]}
        self.op: OperatorNode | None = None
        self.op_diag_log: list = []

    @property
    def operator(self) -> OperatorNode:
        """The operator node (enable, estop, diagnostics); only inside ``with GraphSession(plan) as g:``."""
        if self.op is None:
            raise LaunchError("the graph session has not started (use: with GraphSession(plan) as g:)")
        return self.op

    def run_info(self) -> dict:
        mode = "graph-lockstep" if self.plan.lockstep else "graph-realtime"
        return make_run_info(self.scenario, self.players, mode,
                             {"parameters": yaml.safe_load(self.graph.params.read_text()),
                              "ros_domain_id": self.graph.env["ROS_DOMAIN_ID"],
                              "network": "host" if self.plan.network else "localhost"})

    def __enter__(self) -> "GraphSession":
        for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE",
                  "FASTDDS_DEFAULT_PROFILES_FILE"):
            if k in self.graph.env:
                os.environ[k] = self.graph.env[k]
        if self.handle_signals:
            rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
            signal.signal(signal.SIGINT, self._on_signal)
            signal.signal(signal.SIGTERM, self._on_signal)
        else:
            rclpy.init()
        self.op = OperatorNode(namespace=self.plan.namespace)
        self.t0 = time.monotonic()
        try:
            self.graph.start_all()
            self.operator.publish_run_info(run_info_yaml(self.run_info()))
            self.wait_ready()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _on_signal(self, *_args) -> None:
        self.stop_requested = True

    def wait_ready(self, names: list[str] | None = None) -> float:
        """Block until every node (or ``names``) is up and every topic matched; returns the time taken [s]."""
        t0 = time.monotonic()
        nodes, subs, pubs = self.graph.expected({p.joint_index: tuple(p.neighbours) for p in self.players})
        if names is not None:
            nodes = names
        missing: list[str] = []

        def ready() -> bool:
            nonlocal missing
            missing = self.operator.graph_ready(nodes, subs, pubs) or self.operator.matches_missing(nodes, subs, t0)
            return not missing or self.stop_requested or bool(self.dead())

        self.operator.spin_for(self.plan.ready_timeout_s, ready)
        if self.dead():
            raise LaunchError(f"node(s) exited during start-up: {self.dead()}")
        if missing and not self.stop_requested:
            raise LaunchError(f"graph not ready after {self.plan.ready_timeout_s:g} s: {'; '.join(missing)}")
        self.operator.spin_for(0.2)
        self.summary.setdefault("ready_s", time.monotonic() - self.t0)
        return time.monotonic() - t0

    def dead(self) -> dict[str, int]:
        """Exit codes of the graph's processes that have ended."""
        return self.graph.ended()

    def enable(self) -> None:
        self.operator.estop(False)
        self.operator.enable(True)

    def cpu_snapshot(self) -> dict[str, float]:
        """CPU seconds used so far by each running node (from /proc)."""
        return {k: cpu_seconds(p.pid) for k, p in self.graph.procs.items() if p.poll() is None}

    def __exit__(self, *exc) -> None:
        self.summary["argv"] = self.graph.specs
        self.summary["exit_codes"] = self.graph.stop_all()
        self.summary["cpu_s"] = dict(self.graph.cpu)
        if self.op is not None:
            self.op_diag_log = list(self.operator.diag_log)
            self.operator.destroy_node()
            self.op = None
        rclpy.try_shutdown()


def authority_incident(diag_log: list, bridge: str) -> dict:
    """The bridge's last command-authority report with refused commands or foreign publishers ({} = none)."""
    for _t, name, _level, message, values in reversed(diag_log):
        if name == bridge and (int(values.get("commands_refused", "0")) > 0
                               or any(k.endswith("_foreign_publishers") for k in values)):
            keep = {k: v for k, v in values.items() if k == "commands_refused" or "_refused_" in k
                    or k.endswith("_foreign_publishers") or k == "command_authority"}
            return {"level": "ERROR", "message": message, **keep}
    return {}


def run_plan(plan: LaunchPlan) -> int:
    """The inner launcher (in the namespace): start, gate, enable, wait, stop. Returns the exit code."""
    code = 0
    session = GraphSession(plan, handle_signals=True)
    try:
        with session as g:
            print(f"[mrm launch] graph up in {g.summary['ready_s']:.1f} s: enabling", flush=True)
            cpu0 = g.cpu_snapshot()  # CPU per process from here on is the run's (start-up excluded)
            g.enable()
            bridge = g.graph.procs[g.graph.bridge_process]
            bridge_name = g.graph.desc.bridge_node.name
            t_run = time.monotonic()

            def step() -> None:
                g.operator.spin_for(WATCH_STEP_S)
                g.graph.sample_cpu()

            code = watch_run(step, lambda: bridge.poll() is not None, lambda: g.operator.latest_values(bridge_name),
                             lambda: g.graph.ended(but=(g.graph.bridge_process,)),
                             lambda: g.stop_requested, None if plan.lockstep else RunGuard(), "mrm launch")
            g.summary["run_s"] = time.monotonic() - t_run
            g.graph.sample_cpu()
            g.summary["cpu_run_s"] = {k: g.graph.cpu[k] - c for k, c in cpu0.items() if k in g.graph.cpu}
            if bridge.poll() is not None:
                code = code or bridge.poll() or 0
                g.operator.spin_for(0.5)  # let the recorder take the last messages
            if g.stop_requested:
                print("[mrm launch] interrupted: stopping the graph", flush=True)
    except LaunchError as exc:
        print(f"[mrm launch] error: {exc}", flush=True)
        code = 2
    session.summary["exit_code"] = code
    incident = authority_incident(session.op_diag_log, "sim_bridge")
    if incident:
        session.summary["command_authority"] = incident
        print(f"[mrm launch] ERROR: {incident['message']}", flush=True)
    (plan.out / "launch.json").write_text(json.dumps(session.summary, indent=1, default=str))
    return code


