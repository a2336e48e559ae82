"""`mrm bag info` / `mrm bag repair` through the CLI app."""

from __future__ import annotations

import os

from test_repair import _make_bag
from typer.testing import CliRunner

from mrm_common.bag import read_bag
from mrm_tools.cli import app


def test_info_and_repair_commands(tmp_path):
    bag = tmp_path / "bag"
    mcap_path = _make_bag(bag, n=2000)
    os.truncate(mcap_path, os.path.getsize(mcap_path) // 2)
    (bag / "metadata.yaml").unlink()
    kept = sum(1 for _ in read_bag(bag))
    runner = CliRunner()
    info = runner.invoke(app, ["bag", "info", str(bag)])
    assert info.exit_code == 0 and "incomplete" in info.output and "/mrm/joint_states" in info.output
    result = runner.invoke(app, ["bag", "repair", str(bag)])
    assert result.exit_code == 0, result.output
    assert f"recovered {kept} messages" in " ".join(result.output.split())  # rich wraps lines
    assert (bag / "metadata.yaml").is_file()
    again = runner.invoke(app, ["bag", "repair", str(bag)])
    assert again.exit_code == 0 and "nothing to repair" in " ".join(again.output.split())
