"""``mrm bag``: inspect and repair recorded bags (``mrm bag info BAG``, ``mrm bag repair BAG``)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

console = Console()
bag_app = typer.Typer(name="bag", help="Inspect and repair rosbag2 (MCAP) bags.", no_args_is_help=True)


@bag_app.command("repair")
def repair_command(
    bag: Path = typer.Argument(..., help="bag directory (holds metadata.yaml and/or <name>_0.mcap)"),
    keep_original: bool = typer.Option(False, "--keep-original", help="keep the damaged MCAP as <file>.damaged"),
    force: bool = typer.Option(False, "--force", help="rewrite even a bag that is already complete"),
) -> None:
    """Make a bag cut short (SIGKILL, power loss, full disk) complete again: keeps every whole chunk."""
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_common.bag.repair import repair

    report = repair(bag, keep_original=keep_original, force=force)
    console.print(report.summary())
    if report.repaired:
        table = Table(title="recovered messages per topic")
        table.add_column("topic")
        table.add_column("messages", justify="right")
        for topic, count in sorted(report.per_topic.items()):
            table.add_row(topic, str(count))
        console.print(table)
        if report.backup is not None:
            console.print(f"original kept as {report.backup}")


@bag_app.command("info")
def info_command(bag: Path = typer.Argument(..., help="bag directory or .mcap file")) -> None:
    """Topics, types, message counts and duration (read sequentially: works on unfinished bags too)."""
    # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
    from mrm_common.bag.reader import McapScan, mcap_files

    for file in mcap_files(bag):
        scan = McapScan(file)
        counts: dict[int, int] = {}
        first = last = None
        for channel, message in scan.messages():
            counts[channel.id] = counts.get(channel.id, 0) + 1
            first = message.log_time if first is None else min(first, message.log_time)
            last = message.log_time if last is None else max(last, message.log_time)
        duration = 0.0 if first is None or last is None else (last - first) * 1e-9
        state = "complete" if scan.complete else f"incomplete: {scan.stop_reason} (run 'mrm bag repair {bag}')"
        console.print(f"{file}: {sum(counts.values())} messages, {duration:.3f} s, {state}")
        table = Table()
        for column in ("topic", "type", "messages", "QoS durability"):
            table.add_column(column, justify="right" if column == "messages" else "left")
        for channel in scan.channels.values():
            schema = scan.schemas.get(channel.schema_id)
            qos = channel.metadata.get("offered_qos_profiles", "")
            durability = "transient_local" if "transient_local" in qos else "volatile" if qos else "?"
            table.add_row(channel.topic, schema.name if schema else "?", str(counts.get(channel.id, 0)), durability)
        console.print(table)


def register(app: typer.Typer) -> None:
    """Add ``mrm bag …`` to the main app."""
    app.add_typer(bag_app, name="bag")
