"""``mrm view [BAG]``: the Foxglove live view (WebSocket on 127.0.0.1), of a running graph or a bag."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from mrm_tools.commands.common import console

ViewPortOpt = typer.Option(8765, "--view-port", "--port", help="WebSocket port of the view (127.0.0.1)")


def register(app: typer.Typer) -> None:
    @app.command("view")
    def view_cmd(
        bag: Optional[Path] = typer.Argument(None, help="bag directory or .mcap; none = the running graph"),
        port: int = ViewPortOpt,
        rate: float = typer.Option(60.0, "--rate", help="display rate [Hz] (0 = every message)"),
        speed: float = typer.Option(1.0, "--speed", help="bag: playback speed (× recorded pace)"),
        paused: bool = typer.Option(False, "--paused", help="bag: start paused"),
        loop: bool = typer.Option(False, "--loop", help="bag: start again at the end"),
        seconds: float = typer.Option(0.0, "--for", help="stop after this many seconds (0 = until Ctrl-C)"),
    ) -> None:
        """Serve the Foxglove app on ws://127.0.0.1:PORT: 3D robot, /tf, markers, plots, diagnostics.

        In Foxglove: Open connection → Foxglove WebSocket → ws://localhost:8765, then import
        config/foxglove/mrm_view_layout.json (docs/viewing.md)."""
        if bag is None:
            # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
            from mrm_tools.view.live_node import serve_live

            console.print(f"mrm view: the running graph on ws://127.0.0.1:{port} (Ctrl-C to stop)")
            raise typer.Exit(serve_live(port=port, rate_hz=rate))
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_tools.view.bag_player import BagPlayer

        player = BagPlayer(bag, port=port, rate_hz=rate, speed=speed, start_playing=not paused, loop=loop)
        span = (player.end_ns - player.start_ns) * 1e-9
        console.print(f"mrm view: {bag} ({len(player.items)} messages shown, {span:.2f} s) on "
                      f"ws://127.0.0.1:{player.server.port} (Ctrl-C to stop)")
        try:
            player.run(until=seconds or None)
        except KeyboardInterrupt:
            pass
        finally:
            player.stop()
            time.sleep(0.1)
