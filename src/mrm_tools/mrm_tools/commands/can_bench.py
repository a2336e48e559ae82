"""``mrm can-bench SCENARIO --out DIR``: the graph through can_bridge ↔ CAN ↔ module_emulator, recorded.

Graph mode (default): ``launcher.Graph`` with can_bridge + module_emulator in place of
sim_bridge, on the loopback-only bus ``mrm_loopback`` (UDP on 127.0.0.1) inside a private
network namespace; players, estimator and recorder as in ``mrm launch``. Writes
``OUT/bag`` (contract bag), ``OUT/can.log`` (candump log of the bus:
``python -m can.player -i virtual OUT/can.log`` replays it), ``OUT/metrics.json``,
``OUT/can_bench.json`` (exit codes, final diagnostics of both CAN nodes, bus load from the log).
Lockstep by default (``--realtime`` for the timer-driven bridge). ``--in-process`` runs the same
loop as ``mrm sim`` with the plant replaced by the CAN path (no ROS, no processes).

The start/gate/enable/stop sequence follows ``mrm_tools.launcher.run_plan`` (written for
sim_bridge); if the launcher gains a bridge choice, :func:`mrm_tools.can_bench_node.run_can_plan` reduces to :class:`CanGraph`.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Optional

import typer
import yaml

from mrm_tools.commands.common import ControllerOpt, DurationOpt, NamespaceOpt, SeedOpt, console, print_metrics, write_metrics_json

CAN_LOG = "can.log"
BRIDGE_STATS = "can_bridge_stats.json"
"""can_bridge's run statistics (cycles, missed and held cycles, latency, tick timing)."""
BRIDGE = "can_bridge"
EMULATOR = "module_emulator"


def can_graph_class():
    """``launcher.Graph`` of the CAN description (``bridge="can"``: can_bridge + module_emulator in
    place of sim_bridge), with the CAN nodes' parameter sections; built lazily (the launcher is imported on use)."""
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_common.ros.run_params import any_namespace, plain_sections
    from mrm_tools.launcher import Graph, LaunchPlan

    class CanGraph(Graph):
        """The graph with the CAN path in place of sim_bridge."""

        def __init__(self, plan: LaunchPlan, n: int, can_params: dict, env: dict[str, str] | None = None,
                     neighbours: dict[int, tuple[int, ...]] | None = None) -> None:
            super().__init__(plan, n, env, neighbours=neighbours, bridge="can")
            data = plain_sections(yaml.safe_load(self.params.read_text()))
            for name in (BRIDGE, EMULATOR):
                data[name] = {"ros__parameters": dict(can_params.get(name, {}))}
            self.params.write_text("# written by mrm can-bench\n" + yaml.safe_dump(any_namespace(data), sort_keys=False))

        def start(self, name: str):
            """As ``Graph.start`` (the bridge one SCHED_FIFO step above the loop's nodes); the emulator,
            which stands for the modules' firmware, one more above it."""
            if self.plan.rt_priority <= 0 or name != EMULATOR:
                return super().start(name)
            env = self.env
            self.env = {**env, "MRM_RT_PRIORITY": str(min(99, self.plan.rt_priority + 2))}
            try:
                return super().start(name)
            finally:
                self.env = env

        def stop_order(self) -> list[str]:
            """can_bridge first (torque off), the emulator, players and estimator, the recorder last."""
            order = super().stop_order()
            return order[:1] + [k for k in order[1:] if k == EMULATOR] + [k for k in order[1:] if k != EMULATOR]

    return CanGraph


def can_params(out: Path, lockstep: bool, port: int, faults: dict, protocol: str = "") -> dict:
    """can_bridge / module_emulator parameter sections of the run's parameter file
    (``protocol``: mrm, cia402 or '' = the robot description's)."""
    bus = {"interface": "mrm_loopback", "channel": f"127.0.0.1:{port}", "protocol": protocol}
    emu = {**bus, "interface_args": "index=1, size=2", "command_timeout_s": 0.02}
    emu.update({f"fault_{k}": v for k, v in faults.items()})
    bridge = {**bus, "interface_args": "index=0, size=2", "can_log": str((out / CAN_LOG).resolve()),
              "exit_when_done": True, "stats_file": str((out / BRIDGE_STATS).resolve())}
    if faults and lockstep:
        bridge["lockstep_feedback_wait_s"] = 0.2  # lost frames are expected: count and hold them, go on
    return {BRIDGE: bridge,
            EMULATOR: emu}


def _parse_faults(text: str) -> dict:
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_hw_bridge.settings import EMULATOR_FIELDS, parse_interface_args

    faults = parse_interface_args(text or "")
    bad = [k for k in faults if f"fault_{k}" not in EMULATOR_FIELDS]
    if bad:
        raise typer.BadParameter(f"unknown fault {bad[0]!r} (known: drop_rate, delay_s, corrupt_rate, unknown_rate, "
                                 "reset_node, reset_cycle, bus_off_cycle, bus_off_s, fault_node, fault_cycle, "
                                 "heartbeat_loss_node, heartbeat_loss_cycle, seed)", param_hint="--faults")
    return faults


def _in_process(sc, out_dir: Path, protocol: str = "") -> None:
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_tools.bench.can import log_summary
    from mrm_tools.can_inprocess import can_components
    from mrm_tools.lockstep import run_scenario
    from mrm_tools.sim_recorder import SimRecorder

    rig = can_components(sc, can_log=str(out_dir / CAN_LOG), protocol=protocol)
    recorder = SimRecorder(out_dir / "bag", sc, rig.components, mode="can-bench-in-process")
    try:
        run = run_scenario(sc, observer=recorder, progress=True, components=rig.components)
    finally:
        recorder.close()
        rig.close()
    diag = rig.core.diagnostics(rig.loop._now())
    console.print(f"in-process CAN: {run.wall_s:.2f} s wall ({run.realtime_factor:.2f}× real time), "
                  f"bridge {diag.message}, lost {diag.values['lost_feedback']}, malformed {diag.values['malformed_frames']}")
    print_metrics([run.metrics])
    summary = {"mode": "can-bench-in-process", "realtime_factor": run.realtime_factor, "diagnostics": diag.values,
               "can_log": log_summary(out_dir / CAN_LOG, sc.rate_hz)}
    (out_dir / "can_bench.json").write_text(json.dumps(summary, indent=1, default=str))
    write_metrics_json(out_dir / "metrics.json", run.metrics, {"mode": "can-bench-in-process"})


def register(app: typer.Typer) -> None:
    @app.command("can-bench")
    def can_bench(
        scenario: str = typer.Argument(..., help="scenario YAML, or a name under config/scenarios/ (e.g. nominal)"),
        out: Optional[Path] = typer.Option(None, "--out", help="output folder (default runs/<scenario>_<controller>_can)"),
        realtime: bool = typer.Option(False, "--realtime", help="timer-driven SYNC at the control rate (default lockstep)"),
        in_process: bool = typer.Option(False, "--in-process", help="no ROS: mrm sim's loop with the plant behind CAN"),
        faults: str = typer.Option("", "--faults", help="emulator faults, e.g. 'drop_rate=0.05, reset_node=2, reset_cycle=500'"),
        controller: Optional[str] = ControllerOpt,
        seed: Optional[int] = SeedOpt,
        duration: Optional[float] = DurationOpt,
        namespace: str = NamespaceOpt,
        protocol: str = typer.Option("", "--protocol", help="module protocol: mrm or cia402 (default: the robot "
                                     "description's can.protocol, else mrm)"),
        port: int = typer.Option(47500, "--port", min=1024, max=65000, help="mrm_loopback UDP port base on 127.0.0.1"),
        domain_id: Optional[int] = typer.Option(None, "--domain-id", min=0, max=232, help="ROS_DOMAIN_ID (default random)"),
        rt_priority: int = typer.Option(20, "--rt-priority", min=0, max=97,
                                        help="real time: SCHED_FIFO priority of the loop's nodes where permitted "
                                             "(can_bridge +1, module_emulator +2, recorder below); 0 = off"),
        view: bool = typer.Option(False, "--view", help="also serve the live Foxglove view (mrm view) on 127.0.0.1"),
        view_port: int = typer.Option(8765, "--view-port", min=1, max=65535, help="port of --view"),
        composed: bool = typer.Option(True, "--composed/--per-process",
                                      help="can_bridge, players and estimator in one process (mrm_bringup control_graph), "
                                           "as mrm launch; module_emulator (the modules) stays a process of its own"),
    ) -> None:
        """The graph through can_bridge ↔ CAN (loopback only) ↔ module_emulator: bag + CAN log + metrics."""
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_common.ros.scenario_select import node_scenario
        from mrm_tools.launcher import BAG_DIR, LaunchPlan

        fault_map = _parse_faults(faults)
        if protocol not in ("", "mrm", "cia402"):
            raise typer.BadParameter(f"unknown protocol {protocol!r} (mrm, cia402)", param_hint="--protocol")
        sc = node_scenario(scenario, controller or "", -1 if seed is None else seed, duration or 0.0)
        lockstep = not realtime
        out_dir = out or Path("runs") / f"{sc.name}_{sc['controller']['name']}_can"
        if (out_dir / BAG_DIR).exists():
            raise typer.BadParameter(f"{out_dir / BAG_DIR} exists already; choose another --out", param_hint="--out")
        out_dir.mkdir(parents=True, exist_ok=True)
        console.print(f"[bold]mrm can-bench[/bold] {sc.name}: controller {sc['controller']['name']}, {sc.rate_hz:g} Hz, "
                      f"{sc['duration_s']:g} s, seed {sc['seed']}, "
                      f"{'in-process' if in_process else ('lockstep' if lockstep else 'real time')}")
        if in_process:
            if fault_map:
                raise typer.BadParameter("--faults needs the graph mode", param_hint="--faults")
            _in_process(sc, out_dir, protocol)
            return
        plan = LaunchPlan(scenario=str(sc.path or scenario), out_dir=str(out_dir.resolve()), lockstep=lockstep,
                          controller=controller or "", seed=-1 if seed is None else seed, duration=duration or 0.0,
                          domain_id=domain_id, rt_priority=0 if lockstep else rt_priority, namespace=namespace,
                          view_port=view_port if view else 0, composed=composed)
        plan_file = out_dir / "can_plan.json"
        plan_file.write_text(json.dumps({**asdict(plan), "can_params": can_params(out_dir, lockstep, port, fault_map,
                                                                                   protocol)},
                                        indent=1))
        code = _launch_inner(plan_file)
        _report(out_dir, sc, lockstep)
        if code:
            console.print(f"[red]mrm can-bench: stopped with exit code {code} (logs in {out_dir / 'logs'})[/red]")
            raise typer.Exit(code)


def _launch_inner(plan_file: Path) -> int:
    """Run the inner part in a private network namespace (as ``launcher.launch`` does)."""
    import subprocess

    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_tools.graph_procs import graph_env, private_netns, wait_forwarding_sigint

    env = graph_env()
    if json.loads(plan_file.read_text()).get("view_port"):
        console.print("--view: the graph stays in this network namespace (localhost-only DDS) so the view's port "
                      "on 127.0.0.1 is reachable")
        return wait_forwarding_sigint(subprocess.Popen([sys.executable, "-m", "mrm_tools.commands.can_bench",
                                                        str(plan_file)], env=env))
    argv = private_netns([sys.executable, "-m", "mrm_tools.commands.can_bench", str(plan_file)], env,
                         "[yellow]unshare -n not permitted: localhost-only DDS and a 127.0.0.1 CAN bus[/yellow]",
                         console.print)
    return wait_forwarding_sigint(subprocess.Popen(argv, env=env))


def _report(out_dir: Path, sc, lockstep: bool) -> None:
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_tools.bench.can import log_summary
    from mrm_tools.launcher import BAG_DIR

    summary_path = out_dir / "can_bench.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    if (out_dir / CAN_LOG).is_file():
        summary["can_log"] = log_summary(out_dir / CAN_LOG, sc.rate_hz)
        c = summary["can_log"]
        console.print(f"CAN log: {c.get('frames', 0)} frames, {c.get('bits_per_cycle', float('nan')):.0f} bit/cycle → "
                      f"{100 * c.get('load_at_control_rate', float('nan')):.1f} % of 1 Mbit/s at {sc.rate_hz:g} Hz")
    for name, d in summary.get("diagnostics", {}).items():
        v = d["values"]
        keys = ("lost_feedback", "late_feedback", "malformed_frames", "error_frames", "timeouts", "dropped_in",
                "dropped_out", "joint_1_module")
        console.print(f"{name}: level {d['level']} {d['message']}; " +
                      ", ".join(f"{k} {v[k]}" for k in keys if k in v))
    summary_path.write_text(json.dumps(summary, indent=1, default=str))
    bag = out_dir / BAG_DIR
    if (bag / "metadata.yaml").is_file():
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_tools.bag_series import series_from_bag
        from mrm_tools.metrics import compute_metrics

        metrics = compute_metrics(series_from_bag(bag))
        print_metrics([metrics])
        extra = {"mode": "can-bench-lockstep" if lockstep else "can-bench-realtime", **run_figures(summary, out_dir)}
        stop = extra.get("safe_stop")
        if stop:
            console.print(f"[yellow]the run ended in a safe state: {stop['state']}[/yellow] (metrics over the valid "
                          f"part: tracking {100 * metrics['valid_fraction']['tracking']:.1f} %, commands "
                          f"{100 * metrics['valid_fraction']['effort']:.1f} % of the window)")
        write_metrics_json(out_dir / "metrics.json", metrics, extra)
        console.print(f"bag:     {bag}\nCAN log: {out_dir / CAN_LOG}\nmetrics: {out_dir / 'metrics.json'}")


def run_figures(summary: dict, out_dir: Path) -> dict:
    """The bridge's own figures for metrics.json: missed/held cycles, feedback losses, the safe stop (if any)."""
    out: dict = {}
    stats_path = out_dir / BRIDGE_STATS
    if stats_path.is_file():
        st = json.loads(stats_path.read_text())
        out["bridge"] = {k: st.get(k) for k in ("cycles", "published_cycles", "missed_cycles", "held_cycles",
                                                 "longest_hold_cycles", "command_lifetime_s", "stale_events",
                                                 "latency_p50_us", "latency_p99_us", "worst_tick_gap_us")}
        out["bridge"]["can"] = st.get("can", {})
    d = summary.get("diagnostics", {}).get(BRIDGE)
    if d is not None:
        state = d["values"].get("supervisor_state", "")
        stale = d["values"].get("stale_joints", "")
        if state in ("compliant_stop", "estop") or stale:
            out["safe_stop"] = {"state": state if not stale else f"{state}; stale joints {stale}",
                                "level": d["level"], "message": d["message"]}
    return out


def _main() -> None:
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_tools.launcher import LaunchPlan

    data = json.loads(Path(sys.argv[1]).read_text())
    params = data.pop("can_params")
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_tools.can_bench_node import run_can_plan

    sys.exit(run_can_plan(LaunchPlan(**data), params))


if __name__ == "__main__":
    _main()
