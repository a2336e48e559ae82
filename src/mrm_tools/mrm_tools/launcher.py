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
import secrets
import signal
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml

from mrm_common.command_authority import COMMAND_KEY_ENV, new_command_key
from mrm_common.channel_relay import ENV_VIEW_CHANNEL, ENV_VIEW_TOPICS
from mrm_common.record_channel import ENV_CHANNEL, ENV_TOPICS
from mrm_bringup.graph_description import COMPOSED_PROCESS, GraphDescription, NodeSpec, describe_graph
from mrm_common import topics as T
from mrm_common.ros.run_params import any_namespace, plain_sections
from mrm_common.ros.scenario_select import node_scenario
from mrm_common.scenario import Scenario, config_dir
from mrm_common.topics import NAMESPACE, normalize_namespace, qualified_name
from mrm_tools.view.display import shown_topics
from mrm_tools.view.live_node import VIEW_PRIORITY_ENV, view_priority
from mrm_tools.graph_procs import LaunchError  # noqa: F401  (re-exported for callers)
from mrm_tools.graph_procs import (ManagedProcess, cpu_seconds, graph_env, in_netns, netns_permitted,
                                   resolve_executable, wait_forwarding_sigint)

BAG_DIR = "bag"
VIEW_NODE = "mrm_view"
COUNTS_DIR = "counts"
"""Per-process published-message counts (``<process>.json``), compared with the bag after the run."""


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
        namespace: the graph's ROS namespace (topics are relative names in it; default ``/mrm``).
        composed: bridge, controllers and estimator in one process (``mrm_bringup control_graph``,
            in-process hand-over; :mod:`mrm_bringup.graph_description`); False = one process per node.
        rt_priority: > 0 runs the cycle's nodes with SCHED_FIFO at this priority (the bridge one
            above) where permitted (root or CAP_SYS_NICE; the kernel's RT throttling still leaves
            5 % to others); the recorder runs below them (:func:`recorder_priority`). 0 = normal for all.
        record_channel: the recorder takes the cycle topics over the recording channel
            (:mod:`mrm_common.record_channel`; False: over DDS, like ``ros2 bag record``).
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
    composed: bool = False
    namespace: str = NAMESPACE
    view_port: int = 0
    record_channel: bool = True

    @property
    def out(self) -> Path:
        return Path(self.out_dir)


def plan_scenario(plan: LaunchPlan) -> Scenario:
    """The scenario the nodes will load (same overrides as :mod:`mrm_common.ros.run_params`)."""
    return node_scenario(plan.scenario, plan.controller, plan.seed, plan.duration)


RECORDER_PRIORITY_BELOW = 10
"""The recorder's SCHED_FIFO priority is this far below the cycle's nodes."""


def recorder_priority(rt_priority: int) -> int:
    """SCHED_FIFO priority of the recorder for a cycle at ``rt_priority`` (0 = normal scheduling).

    Below every cycle node, so a writer burst never holds a core from a player (measured at the same
    priority: 38 ms), but above normal-priority work: at normal priority on a loaded 2-core machine
    (CPU hogs, other work) the recorder got 0.4-22 % of a core for ≈ 12 000 messages/s and the bag
    lost up to half of the messages (`mrm bench --only realtime`, docs/benchmarks.md)."""
    return max(1, rt_priority - RECORDER_PRIORITY_BELOW) if rt_priority > 0 else 0


def write_params(plan: LaunchPlan, desc: GraphDescription) -> Path:
    """``out_dir/params.yaml``: config/params/mrm.yaml with this run's values (one file for every node)."""
    base = plain_sections(yaml.safe_load((config_dir() / "params" / "mrm.yaml").read_text()))
    common = base["/**"]["ros__parameters"]
    common.update(scenario=str(plan.scenario), controller=plan.controller, seed=int(plan.seed),
                  duration=float(plan.duration), lockstep=bool(plan.lockstep))
    base["sim_bridge"]["ros__parameters"].update(plan.bridge_params)
    base["recorder"]["ros__parameters"]["out"] = str((plan.out / BAG_DIR).resolve())
    for section, values in desc.params_sections().items():
        base.setdefault(section, {"ros__parameters": {}})["ros__parameters"].update(values["ros__parameters"])
    for section, values in plan.node_params.items():
        base.setdefault(section, {"ros__parameters": {}})["ros__parameters"].update(values)
    path = plan.out / "params.yaml"
    path.write_text("# written by mrm launch from config/params/mrm.yaml\n" + yaml.safe_dump(any_namespace(base), sort_keys=False))
    return path


def node_argv(exe: str, node: str, params: Path, install_dirs: list[Path], spec: NodeSpec | None = None,
              namespace: str = NAMESPACE) -> list[str]:
    """How ``ros2 run <pkg> <exe> --ros-args -r __node:=<node> -r __ns:=<namespace> --params-file <params>`` runs here."""
    where = resolve_executable(spec.executable, install_dirs, spec.package, spec.module) if spec else \
        resolve_executable(exe, install_dirs)
    return [*where, "--ros-args", "-r", f"__node:={node}", "-r", f"__ns:={namespace}", "--params-file", str(params)]


def process_argv(desc: GraphDescription, process: str, params: Path, install_dirs: list[Path],
                 namespace: str = NAMESPACE) -> list[str]:
    """argv of one process of the graph: a node's executable, or the composed ``control_graph``."""
    if process == COMPOSED_PROCESS:
        names = ",".join(nd.name for nd in desc.composed_nodes)
        where = resolve_executable(COMPOSED_PROCESS, install_dirs, "mrm_bringup", "mrm_bringup.control_graph")
        return [*where, "--bridge", desc.bridge, "--nodes", names, "--ros-args", "-r", f"__ns:={namespace}",
                "--params-file", str(params)]
    spec = desc.node(process)
    return node_argv(spec.executable, spec.name, params, install_dirs, spec, namespace)


class Graph:
    """The graph's processes, built from its :class:`~mrm_bringup.graph_description.GraphDescription`
    (tests use it directly to kill and restart nodes; ``procs`` is keyed by process name: the node
    name, or ``control_graph`` for the composed process)."""

    def __init__(self, plan: LaunchPlan, n: int, env: dict[str, str] | None = None,
                 neighbours: dict[int, tuple[int, ...]] | None = None, bridge: str = "sim") -> None:
        self.plan = plan
        self.n = n
        self.desc = describe_graph(n, bridge=bridge, lockstep=plan.lockstep, record=plan.record,
                                   composed=plan.composed, neighbours=neighbours, record_channel=plan.record_channel)
        plan.out.mkdir(parents=True, exist_ok=True)
        self.params = write_params(plan, self.desc)
        self.env = env or graph_env(plan.domain_id, plan.network)
        self.env["MRM_RT_PRIORITY"] = str(int(plan.rt_priority))
        # the run's command key: the bridge takes only commands its controllers signed (docs/security.md)
        self.env.setdefault(COMMAND_KEY_ENV, new_command_key())
        self.env["MRM_COUNTS_DIR"] = str((plan.out / COUNTS_DIR).resolve())
        dirs = [Path(d) for d in plan.install_dirs]
        ns = normalize_namespace(plan.namespace)
        if self.desc.channel_topics:  # the recorder listens, every publishing process connects
            self.env[ENV_CHANNEL] = f"mrm-record-{os.getpid()}-{secrets.token_hex(4)}"
            self.env[ENV_TOPICS] = ",".join(qualified_name(t, ns) for t in self.desc.channel_topics)
        self.specs: dict[str, list[str]] = {p: process_argv(self.desc, p, self.params, dirs, ns)
                                            for p in self.desc.processes()}
        self.bridge_process = self.desc.process_of(self.desc.bridge_node.name)
        if plan.view_port:
            self.specs[VIEW_NODE] = [sys.executable, "-m", "mrm_tools.view.live_node", str(int(plan.view_port))]
            if self.desc.channel_topics:  # the recorder relays the view's cycle topics: no DDS reader in the loop
                self.env[ENV_VIEW_CHANNEL] = f"{self.env[ENV_CHANNEL]}-view"
                shown = shown_topics(n)
                self.env[ENV_VIEW_TOPICS] = ",".join(qualified_name(t, ns) for t in self.desc.channel_topics
                                                     if t in shown)
        self.procs: dict[str, ManagedProcess] = {}
        self.cpu: dict[str, float] = {}

    def start(self, name: str) -> ManagedProcess:
        env = self.env
        if self.plan.rt_priority > 0 and name == self.bridge_process:  # the bridge paces the cycle: above the others
            env = {**env, "MRM_RT_PRIORITY": str(min(99, self.plan.rt_priority + 1))}
        elif name == "recorder":  # below every cycle node (they preempt its writer bursts), above normal work
            env = {**env, "MRM_RT_PRIORITY": str(recorder_priority(self.plan.rt_priority))}
        elif name == VIEW_NODE:  # not part of the loop: below every node of it and the recorder
            env = {**env, "MRM_RT_PRIORITY": "0", VIEW_PRIORITY_ENV: str(view_priority(self.plan.rt_priority))}
        p = ManagedProcess(name, self.specs[name], env, self.plan.out / "logs",
                           sys.stdout if self.plan.echo else None).start()
        self.procs[name] = p
        return p

    def start_all(self) -> None:
        for name in self.specs:  # the description's order: the recorder first, so it misses nothing
            self.start(name)

    def ended(self, but: tuple[str, ...] = ()) -> dict[str, int]:
        """Exit codes of the graph's processes that have ended (those named in ``but`` left out)."""
        codes = {k: p.poll() for k, p in self.procs.items() if k not in but}
        return {k: c for k, c in codes.items() if c is not None}

    def sample_cpu(self) -> None:
        for name, p in self.procs.items():
            if p.poll() is None:
                self.cpu[name] = cpu_seconds(p.pid)

    def stop_order(self) -> list[str]:
        """Bridge first (torque off), the rest, the recorder last (bag finalised)."""
        first = [self.bridge_process] if self.bridge_process in self.procs else []
        last = ["recorder"] if "recorder" in self.procs else []
        return first + [k for k in self.procs if k not in first + last] + last

    def stop_all(self) -> dict[str, int | None]:
        """One SIGINT each in :meth:`stop_order` (the bridge's given time to finish first), then
        SIGTERM / SIGKILL for those still running after ``stop_timeout_s``."""
        self.sample_cpu()
        order = self.stop_order()
        codes = {}
        for name in order:
            self.procs[name].signal(signal.SIGINT)
            if name == self.bridge_process:
                self.procs[name].wait(self.plan.stop_timeout_s)
        for name in order:
            codes[name] = self.procs[name].stop(self.plan.stop_timeout_s, interrupted=True)
        return codes

    def expected(self, neighbours: dict[int, tuple[int, ...]] | None = None) -> tuple[list[str], dict[str, int], dict[str, int]]:
        """Node names and minimum DDS endpoint counts for the readiness gate (from the description:
        inside the composed process the hand-over needs no DDS subscription)."""
        desc = self.desc if neighbours is None else describe_graph(
            self.n, bridge=self.desc.bridge, lockstep=self.plan.lockstep, record=self.plan.record,
            composed=self.plan.composed, neighbours=neighbours, record_channel=self.plan.record_channel)
        skip = {T.DIAGNOSTICS.name, T.ROBOT_DESCRIPTION.name, T.RUN_INFO.name, T.CLOCK.name}
        ns = normalize_namespace(self.plan.namespace)  # the description names topics in the default namespace
        subs = {qualified_name(t, ns): k for t, k in desc.dds_subscribers().items() if t not in skip}
        pubs = {qualified_name(t, ns): 1 for t in desc.publishers() if t not in skip}
        # the view is no part of the loop: the run never waits for it (a slow start only misses the beginning)
        return desc.names, subs, pubs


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
    from mrm_tools.launcher_node import run_plan  # cycle: launcher_node builds on this module; _main is its process

    plan = LaunchPlan(**json.loads(Path(sys.argv[1]).read_text()))
    sys.exit(run_plan(plan))


if __name__ == "__main__":
    _main()
