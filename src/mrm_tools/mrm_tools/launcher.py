"""``mrm launch``: the node graph as separate processes, recorded (contract "Commands").

Outer part (ROS-free, :func:`launch`): validates the scenario, writes the run's parameter
file, and runs the inner part — by default inside a private network namespace
(``unshare -n``, loopback up) with localhost-only discovery and a random ``ROS_DOMAIN_ID``;
``network=True`` opts out. Inner part (``python -m mrm_tools.launcher PLAN.json``,
:func:`mrm_tools.launcher_node.run_plan`, the only part that uses rclpy): starts every executable with the same parameter YAML, prefixes their
logs by node name, publishes ``run_info`` (latched), enables the bridge once every node
and topic match is up, and stops cleanly on Ctrl-C or when the bridge has run the
duration (the recorder finalises the bag on SIGINT). Then the metrics come from the bag.
"""

from __future__ import annotations

import json
import os
import signal
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml

from mrm_common.command_authority import COMMAND_KEY_ENV, new_command_key
from mrm_common.scenario import Scenario, config_dir
from mrm_tools.graph_procs import LaunchError  # noqa: F401  (re-exported for callers)
from mrm_tools.graph_procs import (ManagedProcess, cpu_seconds, graph_env, in_netns, netns_permitted,
                                   resolve_executable, wait_forwarding_sigint)

BAG_DIR = "bag"
VIEW_NODE = "mrm_view"


@dataclass
class LaunchPlan:
    """Everything the inner launcher needs (JSON-serialisable).

    Attributes:
        scenario: scenario path (or name); overrides: the common node parameters set.
        out_dir: run folder (bag in ``out_dir/bag``, logs in ``out_dir/logs``).
        lockstep, record: mode and whether the recorder runs.
        domain_id: ROS_DOMAIN_ID (None = random); network: opt out of localhost-only.
        install_dirs: colcon install folders to take the executables from first.
        ready_timeout_s, stop_timeout_s: start-up gate and per-process stop timeouts.
        bridge_params: extra sim_bridge parameters (e.g. stats_file).
        node_params: extra parameters per params-file section (``"/**"`` = every node).
        rt_priority: > 0 runs the cycle's nodes with SCHED_FIFO at this priority (the bridge one
            above) where permitted (root or CAP_SYS_NICE; the kernel's RT throttling still leaves
            5 % to others); the recorder keeps normal scheduling. 0 = normal for all.
        view_port: > 0 also runs ``mrm view`` (its own process, normal scheduling, niced) serving
            ws://127.0.0.1:view_port; the graph then stays in the host network namespace (localhost-only
            DDS) so the browser can reach the port.
    """

    scenario: str
    out_dir: str
    lockstep: bool = False
    record: bool = True
    controller: str = ""
    seed: int = -1
    duration: float = 0.0
    domain_id: int | None = None
    network: bool = False
    install_dirs: list[str] = field(default_factory=list)
    ready_timeout_s: float = 60.0
    stop_timeout_s: float = 5.0
    bridge_params: dict = field(default_factory=dict)
    node_params: dict = field(default_factory=dict)
    rt_priority: int = 0
    echo: bool = True
    view_port: int = 0

    @property
    def out(self) -> Path:
        return Path(self.out_dir)


def plan_scenario(plan: LaunchPlan) -> Scenario:
    """The scenario the nodes will load (same overrides as :mod:`mrm_common.ros.run_params`)."""
    from mrm_common.ros.scenario_select import node_scenario

    return node_scenario(plan.scenario, plan.controller, plan.seed, plan.duration)


def write_params(plan: LaunchPlan, n: int) -> Path:
    """``out_dir/params.yaml``: config/params/mrm.yaml with this run's values (one file for every node)."""
    base = yaml.safe_load((config_dir() / "params" / "mrm.yaml").read_text())
    common = base["/**"]["ros__parameters"]
    common.update(scenario=str(plan.scenario), controller=plan.controller, seed=int(plan.seed),
                  duration=float(plan.duration), lockstep=bool(plan.lockstep))
    base["sim_bridge"]["ros__parameters"].update(plan.bridge_params)
    base["recorder"]["ros__parameters"]["out"] = str((plan.out / BAG_DIR).resolve())
    for i in range(1, n + 1):
        base[f"joint_{i}_controller"] = {"ros__parameters": {"joint_index": i}}
    for section, values in plan.node_params.items():
        base.setdefault(section, {"ros__parameters": {}})["ros__parameters"].update(values)
    path = plan.out / "params.yaml"
    path.write_text("# written by mrm launch from config/params/mrm.yaml\n" + yaml.safe_dump(base, sort_keys=False))
    return path


def node_argv(exe: str, node: str, params: Path, install_dirs: list[Path]) -> list[str]:
    """How ``ros2 run <pkg> <exe> --ros-args -r __node:=<node> --params-file <params>`` runs here."""
    return [*resolve_executable(exe, install_dirs), "--ros-args", "-r", f"__node:={node}", "--params-file", str(params)]


class Graph:
    """The graph's processes (tests use it directly to kill and restart nodes)."""

    def __init__(self, plan: LaunchPlan, n: int, env: dict[str, str] | None = None) -> None:
        self.plan = plan
        self.n = n
        plan.out.mkdir(parents=True, exist_ok=True)
        self.params = write_params(plan, n)
        self.env = env or graph_env(plan.domain_id, plan.network)
        self.env["MRM_RT_PRIORITY"] = str(int(plan.rt_priority))
        # the run's command key: the bridge takes only commands its controllers signed (docs/security.md)
        self.env.setdefault(COMMAND_KEY_ENV, new_command_key())
        dirs = [Path(d) for d in plan.install_dirs]
        self.specs: dict[str, list[str]] = {"sim_bridge": node_argv("sim_bridge", "sim_bridge", self.params, dirs)}
        for i in range(1, n + 1):
            self.specs[f"joint_{i}_controller"] = node_argv("joint_controller", f"joint_{i}_controller", self.params, dirs)
        self.specs["intention_estimator"] = node_argv("intention_estimator", "intention_estimator", self.params, dirs)
        if plan.record:
            self.specs["recorder"] = node_argv("recorder", "recorder", self.params, dirs)
        if plan.view_port:
            self.specs[VIEW_NODE] = [sys.executable, "-m", "mrm_tools.view.live_node", str(int(plan.view_port))]
        self.procs: dict[str, ManagedProcess] = {}
        self.cpu: dict[str, float] = {}

    def start(self, name: str) -> ManagedProcess:
        env = self.env
        if self.plan.rt_priority > 0 and name == "sim_bridge":  # the bridge paces the cycle: above the others
            env = {**env, "MRM_RT_PRIORITY": str(min(99, self.plan.rt_priority + 1))}
        elif name in ("recorder", VIEW_NODE):  # not part of the loop: a SCHED_FIFO burst would hold a core from it
            env = {**env, "MRM_RT_PRIORITY": "0"}
        p = ManagedProcess(name, self.specs[name], env, self.plan.out / "logs",
                           sys.stdout if self.plan.echo else None).start()
        self.procs[name] = p
        return p

    def start_all(self) -> None:
        for name in ["recorder"] * self.plan.record + [k for k in self.specs if k != "recorder"]:
            self.start(name)

    def sample_cpu(self) -> None:
        for name, p in self.procs.items():
            if p.poll() is None:
                self.cpu[name] = cpu_seconds(p.pid)

    def stop_all(self) -> dict[str, int | None]:
        """Bridge first (torque off), then players and estimator, the recorder last (bag finalised)."""
        self.sample_cpu()
        order = [k for k in self.procs if k == "sim_bridge"] + \
                [k for k in self.procs if k not in ("sim_bridge", "recorder")] + [k for k in self.procs if k == "recorder"]
        codes = {}
        for name in order:
            self.procs[name].signal(signal.SIGINT)
            if name == "sim_bridge":
                self.procs[name].wait(self.plan.stop_timeout_s)
        for name in order:
            codes[name] = self.procs[name].stop(self.plan.stop_timeout_s, interrupted=True)
        return codes

    def expected(self, neighbours: dict[int, tuple[int, ...]]) -> tuple[list[str], dict[str, int], dict[str, int]]:
        """Node names and minimum endpoint counts for the readiness gate."""
        from mrm_common import topics as T

        rec = 1 if self.plan.record else 0
        subs = {T.JOINT_STATES.name: self.n + 1 + rec, T.WRENCH.name: 1 + rec, T.INTENTION.name: self.n + rec,
                T.ENABLE.name: 1, T.ESTOP.name: 1}
        for i in range(1, self.n + 1):
            subs[T.EFFORT_COMMAND.for_joint(i).name] = 1 + rec
            readers = sum(1 for j, nb in neighbours.items() if i in nb)
            subs[T.PLAYER_STATE.for_joint(i).name] = readers + rec
        pubs = {T.EFFORT_COMMAND.for_joint(i).name: 1 for i in range(1, self.n + 1)}
        # the bridge's (or module emulator's) outputs, incl. the evaluation-only ground truth the
        # recorder must not miss at the start of a short run
        for t in (T.JOINT_STATES, T.WRENCH, T.HUMAN_INTENTION_TRUE, T.HUMAN_FORCE_TRUE):
            pubs[t.name] = 1
            if rec:
                subs.setdefault(t.name, rec)
        # with --view the run starts once the view is up too (its diagnostics report its matches), so it shows the start
        return list(self.specs), subs, pubs


def launch(plan: LaunchPlan) -> int:
    """Run the plan, in a private network namespace unless ``plan.network`` (or already in one)."""
    plan.out.mkdir(parents=True, exist_ok=True)
    plan_file = plan.out / "plan.json"
    plan_file.write_text(json.dumps(asdict(plan), indent=1))
    argv = [sys.executable, "-m", "mrm_tools.launcher", str(plan_file)]
    if not plan.network and os.environ.get("MRM_IN_NETNS") != "1":
        if plan.view_port:
            print(f"[mrm launch] --view: the graph stays in this network namespace (localhost-only DDS) so that "
                  f"ws://127.0.0.1:{plan.view_port} is reachable", flush=True)
        elif netns_permitted():
            argv = in_netns(argv)
        else:
            print("[mrm launch] unshare -n not permitted: running with localhost-only DDS instead", flush=True)
    import subprocess

    env = graph_env(plan.domain_id, plan.network)
    env["MRM_IN_NETNS"] = "1" if argv[0] == "unshare" else env.get("MRM_IN_NETNS", "0")
    return wait_forwarding_sigint(subprocess.Popen(argv, env=env))


def _main() -> None:
    from mrm_tools.launcher_node import run_plan

    plan = LaunchPlan(**json.loads(Path(sys.argv[1]).read_text()))
    sys.exit(run_plan(plan))


if __name__ == "__main__":
    _main()
