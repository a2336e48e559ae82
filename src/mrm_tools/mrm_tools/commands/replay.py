"""``mrm replay BAG``: publish a bag into the ROS graph (the twin of ``ros2 bag play``), or regress it."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Optional

import typer

from mrm_tools.commands.common import console


def _print_stats(stats) -> None:
    pct = stats.offset_percentiles_ms()
    total = sum(stats.counts.values())
    console.print(f"replayed {total} messages on {len(stats.counts)} topics in {stats.wall_s:.2f} s wall "
                  f"({stats.bag_span_s:.2f} s of bag, ×{stats.rate:g}, {stats.loops} pass(es))")
    console.print(f"publish time − due time: p50 {pct['p50']:.3f} ms, p99 {pct['p99']:.3f} ms, max {pct['max']:.3f} ms")


def _regress(bag: Path, tolerance: float, graph: bool) -> None:
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_tools.regression import regress_bag

    report = regress_bag(bag, tolerance)
    console.print(report.summary())
    ok = report.passed
    if graph:
        ok = _regress_graph(bag, tolerance) and ok
    if not ok:
        raise typer.Exit(1)


def _regress_graph(bag: Path, tolerance: float) -> bool:
    """The graph variant in its own process, inside a private network namespace where permitted."""
    import subprocess

    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_tools.graph_procs import graph_env, private_netns

    env = graph_env()
    argv = private_netns([sys.executable, "-m", "mrm_tools.nodes.regression_graph", str(bag), repr(tolerance)], env,
                         "[yellow]unshare -n not permitted: graph regression with localhost-only DDS[/yellow]",
                         console.print)
    return subprocess.run(argv, env=env).returncode == 0


def register(app: typer.Typer) -> None:
    @app.command("replay")
    def replay(
        bag: Path = typer.Argument(..., help="bag directory (or .mcap file)"),
        rate: float = typer.Option(1.0, "--rate", help="playback speed: 1 = recorded pace, 10 = ten times faster"),
        topics: Optional[str] = typer.Option(None, "--topics", help="comma-separated subset (absolute, or relative to /mrm)"),
        include_unsafe: bool = typer.Option(False, "--include-unsafe",
                                            help="DANGER: also replay estop, enable, effort_command and the bag's /clock"),
        loop: bool = typer.Option(False, "--loop", help="start over at the end (Ctrl-C stops)"),
        clock: bool = typer.Option(True, "--clock/--no-clock", help="publish /clock generated from the bag times"),
        clock_hz: float = typer.Option(1000.0, "--clock-hz", help="most /clock messages per second of bag time"),
        delay: float = typer.Option(0.5, "--delay", help="seconds between creating the publishers and the first message"),
        regress: bool = typer.Option(False, "--regress",
                                     help="instead of publishing: recompute the commands from joint_states + wrench "
                                          "with fresh cores (run_info) and compare with the recorded ones"),
        graph: bool = typer.Option(False, "--graph", help="with --regress: also with the real nodes (separate processes)"),
        tolerance: float = typer.Option(1e-9, "--tolerance", help="with --regress: largest accepted |Δ effort| [N·m]"),
        wait_for: Optional[str] = typer.Option(None, "--wait-for",
                                               help="comma-separated topics that must have a subscriber before "
                                                    "the first message (at most 10 s)"),
        realtime: bool = typer.Option(False, "--realtime", help="SCHED_FIFO priority for tighter timing "
                                                                 "(needs CAP_SYS_NICE)"),
        stats_json: Optional[Path] = typer.Option(None, "--stats-json", help="write the timing statistics here"),
        list_only: bool = typer.Option(False, "--list", help="print the topics that would be replayed and exit"),
        ros2_topics: bool = typer.Option(False, "--ros2-topics",
                                         help="print only the names that would be replayed, space-separated "
                                              "(for `ros2 bag play BAG --topics $(mrm replay BAG --ros2-topics)`)"),
    ) -> None:
        """Publish a bag's topics at the recorded pace (or ×RATE) with /clock; --regress checks it reproduces."""
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_tools.replay import bag_topics, select_topics

        if regress:
            _regress(bag, tolerance, graph)
            return
        available = bag_topics(bag)
        selection = select_topics(available, topics.split(",") if topics else None, include_unsafe)
        if ros2_topics:
            print(" ".join(t.name for t in selection.selected))
            return
        for t in selection.selected:
            console.print(f"  {t.name:40s} {t.msgtype:36s} {t.count:7d} msgs  {t.qos.reliability}/{t.qos.durability}/"
                          f"{t.qos.depth}")
        if selection.withheld_unsafe:
            console.print(f"[yellow]not replayed (would act on a live robot; --include-unsafe to force): "
                          f"{', '.join(selection.withheld_unsafe)}[/yellow]")
        unsafe = [t.name for t in selection.selected if _unsafe(t.name)]
        if unsafe:
            banner = "!" * 78
            console.print(f"[bold red]{banner}\n  --include-unsafe: REPLAYING {', '.join(unsafe)}\n"
                          f"  These topics stop, enable or drive a robot. Ctrl-C now if one is listening.\n{banner}"
                          "[/bold red]", highlight=False)
            print(f"mrm replay: WARNING: publishing unsafe topics {', '.join(unsafe)}", file=sys.stderr)
            time.sleep(3.0)
        if list_only:
            return
        if not selection.selected:
            console.print("[yellow]nothing to replay[/yellow]")
            return
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_tools.nodes.replay_node import run_replay

        stats = run_replay(bag, selection, rate=rate, clock=clock, clock_hz=clock_hz, loop=loop, delay_s=delay,
                           log=console.print, realtime=realtime,
                           wait_for=[w if w.startswith("/") else f"/mrm/{w}" for w in wait_for.split(",") if w]
                           if wait_for else ())
        _print_stats(stats)
        if stats_json is not None:
            import json

            stats_json.write_text(json.dumps({"rate": stats.rate, "counts": stats.counts, "loops": stats.loops,
                                              "wall_s": stats.wall_s, "bag_span_s": stats.bag_span_s,
                                              "offset_ms": stats.offset_percentiles_ms(),
                                              "interrupted": stats.interrupted}, indent=1))


def _unsafe(name: str) -> bool:
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_tools.replay import is_unsafe

    return is_unsafe(name)
