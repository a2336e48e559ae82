"""``mrm keystore DIR``: an SROS2 keystore with one enclave per node of a robot's graph (docs/security.md)."""

from __future__ import annotations

from pathlib import Path

import typer

from mrm_tools.commands.common import console


def register(app: typer.Typer) -> None:
    @app.command("keystore")
    def keystore_cmd(
        out: Path = typer.Argument(..., help="keystore directory to create (must not exist or be empty)"),
        scenario: str = typer.Option("nominal", "--scenario", help="scenario whose robot sets the joints"),
        prefix: str = typer.Option("/mrm", "--prefix", help="enclave prefix: the graph's namespace (launch argument "
                                   "enclave)"),
    ) -> None:
        """Write an SROS2 keystore (CA, governance, one enclave /mrm/<node> per node with its permissions)."""
        # CLI: imported when this command runs, so `mrm --help` and the other commands start fast
        from mrm_common.ros.scenario_select import node_scenario
        from mrm_description.robot_spec import load_robot
        from mrm_tools.sros2_keystore import create_keystore

        n = load_robot(node_scenario(scenario).robot_path).n
        enclaves = create_keystore(out, n, prefix=prefix)
        console.print(f"keystore {out}: {len(enclaves)} enclaves ({', '.join(enclaves)})")
        console.print("use: ROS_SECURITY_KEYSTORE=... ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce and "
                      f"--ros-args --enclave {prefix.rstrip('/')}/<node>, or the launch argument keystore:={out} "
                      "(needs a Fast DDS built with security; the PyPI one is not)")
