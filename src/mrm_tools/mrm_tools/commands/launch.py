"""``mrm launch SCENARIO [--lockstep] --out DIR``: the run as the node graph, recorded, with metrics."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from mrm_tools.commands.common import ControllerOpt, DurationOpt, NamespaceOpt, SeedOpt, console, print_metrics, write_metrics_json


def register(app: typer.Typer) -> None:
    @app.command("launch")
    def launch_cmd(
        scenario: str = typer.Argument(..., help="scenario YAML, or a name under config/scenarios/ (e.g. nominal)"),
        out: Optional[Path] = typer.Option(None, "--out", help="output folder (default runs/<scenario>_<controller>_graph)"),
        lockstep: bool = typer.Option(False, "--lockstep", help="the bridge steps only when every command arrived"),
        controller: Optional[str] = ControllerOpt,
        seed: Optional[int] = SeedOpt,
        duration: Optional[float] = DurationOpt,
        namespace: str = NamespaceOpt,
        network: bool = typer.Option(False, "--network", help="opt out of the private network namespace and "
                                     "localhost-only DDS (the graph becomes visible on the network)"),
        domain_id: Optional[int] = typer.Option(None, "--domain-id", min=0, max=232, help="ROS_DOMAIN_ID (default random)"),
        record: bool = typer.Option(True, help="run the recorder (bag in OUT/bag)"),
        rt_priority: int = typer.Option(20, "--rt-priority", min=0, max=99,
                                        help="run the nodes with SCHED_FIFO at this priority where permitted "
                                             "(root / CAP_SYS_NICE; normal scheduling otherwise): on a 2-core "
                                             "machine real time needs it; 0 = normal scheduling; "
                                             "not used with --lockstep"),
        view: bool = typer.Option(False, "--view", help="also serve the live Foxglove view (mrm view) on 127.0.0.1"),
        view_port: int = typer.Option(8765, "--view-port", min=1, max=65535, help="port of --view"),
        composed: bool = typer.Option(True, "--composed/--per-process",
                                      help="bridge, controllers and estimator in one process (mrm_bringup "
                                           "control_graph, in-process hand-over; the default) or one process per node"),
        record_channel: bool = typer.Option(True, "--record-channel/--record-dds",
                                            help="the recorder takes the cycle topics over the recording channel "
                                                 "(the default; docs/graph.md) or over DDS as ros2 bag record would"),
        report: bool = typer.Option(False, "--report", help="also write OUT/report (figures like the paper's, the "
                                    "page; as mrm report OUT/bag) from the series read for the metrics"),
    ) -> None:
        """Run a scenario as the node graph, recorded; Ctrl-C stops it cleanly. Fails (exit code 4) when the
        bag lacks a message the publishers counted."""
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_common.ros.scenario_select import node_scenario
        from mrm_tools.launcher import BAG_DIR, LaunchPlan, launch

        sc = node_scenario(scenario, controller or "", -1 if seed is None else seed, duration or 0.0)
        out_dir = out or Path("runs") / f"{sc.name}_{sc['controller']['name']}_graph{'_lockstep' * lockstep}"
        if (out_dir / BAG_DIR).exists():
            raise typer.BadParameter(f"{out_dir / BAG_DIR} exists already; choose another --out", param_hint="--out")
        console.print(f"[bold]mrm launch[/bold] {sc.name}: controller {sc['controller']['name']}, "
                      f"{sc.rate_hz:g} Hz, {sc['duration_s']:g} s, seed {sc['seed']}, "
                      f"{'lockstep' if lockstep else 'real time'}, {'composed' if composed else 'one process per node'}")
        plan = LaunchPlan(scenario=str(sc.path or scenario), out_dir=str(out_dir.resolve()), lockstep=lockstep,
                          record=record, controller=controller or "", seed=-1 if seed is None else seed,
                          duration=duration or 0.0, domain_id=domain_id, network=network,
                          # lockstep is paced by the data, not the clock: real-time priority only starves
                          # the recorder there
                          rt_priority=0 if lockstep else rt_priority, composed=composed, namespace=namespace,
                          view_port=view_port if view else 0, record_channel=record_channel)
        code = launch(plan)
        bag = out_dir / BAG_DIR
        if record and (bag / "metadata.yaml").is_file():
            # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
            from mrm_tools.bag_series import series_from_bag
            from mrm_tools.metrics import compute_metrics

            series = series_from_bag(bag)
            metrics = compute_metrics(series)
            print_metrics([metrics])
            check = completeness(plan, sc)
            write_metrics_json(out_dir / "metrics.json", metrics,
                               {"mode": "graph-lockstep" if lockstep else "graph-realtime",
                                "deployment": "composed" if composed else "per-process",
                                "completeness": check.as_dict()})
            console.print(("[green]" if check.complete else "[red]") + check.summary())
            console.print(f"bag:     {bag}\nmetrics: {out_dir / 'metrics.json'}")
            if report:
                from mrm_tools.report import report_runs

                page = report_runs([series], out_dir / "report").page
                console.print(f"report:  {page} (figures like the paper's Figs. 3-7 in {page.parent / 'figures'})")
            if not check.complete and not code:
                console.print("[red]mrm launch: messages were lost between the graph and the bag "
                              "(see completeness in metrics.json)[/red]")
                raise typer.Exit(4)
        if code:
            console.print(f"[red]mrm launch: the graph stopped with exit code {code} (logs in {out_dir / 'logs'})[/red]")
            raise typer.Exit(code)


def completeness(plan, sc):
    """The bag against the publishers' counters (:mod:`mrm_tools.bag_completeness`)."""
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_bringup.graph_description import describe_graph
    from mrm_description.robot_spec import load_robot
    from mrm_tools.bag_completeness import check_completeness
    from mrm_tools.launcher import BAG_DIR, COUNTS_DIR

    desc = describe_graph(load_robot(sc.robot_path).n, lockstep=plan.lockstep, record=plan.record,
                          composed=plan.composed)
    return check_completeness(plan.out / BAG_DIR, plan.out / COUNTS_DIR, desc.cycle_topics(), list(desc.processes()))
