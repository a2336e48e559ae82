"""The ``mrm`` command line (contract: "Commands"). ROS-free entry point.

Each subcommand lives in ``mrm_tools.commands.<name>`` and registers itself
with :func:`register`; this file only lists them.
"""

from __future__ import annotations

import sys

import typer

from mrm_common.errors import MrmError

app = typer.Typer(
    name="mrm",
    help="mrm: fuzzy nonzero-sum-game control of modular robot manipulators (sim, graph, CAN bench, bags).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

from mrm_tools.commands import bag as _bag  # noqa: E402
from mrm_tools.commands import bench as _bench  # noqa: E402
from mrm_tools.commands import replay as _replay  # noqa: E402
from mrm_tools.commands import report as _report  # noqa: E402
from mrm_tools.commands import results as _results  # noqa: E402
from mrm_tools.commands import sim as _sim  # noqa: E402

_sim.register(app)
_bench.register(app)
_bag.register(app)
_results.register(app)
_replay.register(app)
_report.register(app)
from mrm_tools.commands.launch import register as _register_launch; _register_launch(app)  # noqa: E402,E702
from mrm_tools.commands.can_bench import register as _register_can_bench; _register_can_bench(app)  # noqa: E402,E702
from mrm_tools.commands.view import register as _register_view; _register_view(app)  # noqa: E402,E702
from mrm_tools.commands.keystore import register as _register_keystore; _register_keystore(app)  # noqa: E402,E702


def main() -> None:
    """Console-script entry point: MrmError → one clear line and exit code 2."""
    try:
        app()
    except MrmError as exc:
        typer.secho(f"mrm: error: {exc}", fg="red", err=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
