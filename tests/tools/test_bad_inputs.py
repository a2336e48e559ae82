"""Bad command-line input gets a clear, specific error (no default run, no empty table)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

MRM = [sys.executable, "-m", "mrm_tools.cli"]


def _mrm(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([*MRM, *args], capture_output=True, text=True, timeout=120, cwd=cwd)


@pytest.mark.parametrize("value", ["-1", "0", "nan"])
def test_sim_refuses_a_non_positive_duration(tmp_path, value):
    cp = _mrm("sim", "nominal", "--duration", value, "--out", str(tmp_path / "run"), cwd=tmp_path)
    assert cp.returncode != 0
    assert "--duration" in cp.stderr and "> 0 s" in cp.stderr, cp.stderr
    assert not (tmp_path / "run").exists()  # nothing ran


def test_bad_namespace_is_refused(tmp_path):
    cp = _mrm("sim", "nominal", "--namespace", "2arm", "--out", str(tmp_path / "run"), cwd=tmp_path)
    assert cp.returncode != 0 and "--namespace" in cp.stderr and "not a valid ROS namespace" in cp.stderr


@pytest.mark.parametrize("name", ["some.yaml", "metadata.yaml"])
def test_bag_info_of_a_file_that_is_not_mcap(tmp_path, name):
    f = tmp_path / name
    f.write_text("rosbag2_bagfile_information: {}\n")
    cp = _mrm("bag", "info", str(f), cwd=tmp_path)
    assert cp.returncode != 0
    out = cp.stdout + cp.stderr
    assert "is not an MCAP file" in out and "┃ topic" not in out, out
    if name == "metadata.yaml":
        assert f"the bag is the directory {tmp_path}" in out
