"""`mrm launch` stops cleanly on Ctrl-C: every node stopped, the bag finalised, metrics printed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from graph_support import HERE, _netns_ok
from mrm_tools.graph_procs import graph_env, in_netns

MRM = str(Path(sys.executable).parent / "mrm")


PROCESSES = {"--composed": {"control_graph", "recorder"},  # real time: the plant composed too
             "--per-process": {"sim_bridge", "joint_1_controller", "joint_2_controller", "intention_estimator",
                               "recorder"}}


@pytest.mark.parametrize("deployment", list(PROCESSES))
def test_ctrl_c_stops_the_graph_and_keeps_the_bag(tmp_path, deployment):
    if not _netns_ok():
        pytest.skip("needs `unshare -n` for a private network namespace")
    out = tmp_path / "run"
    argv = in_netns([MRM, "launch", str(HERE / "data" / "graph200.yaml"), "--duration", "60", "--out", str(out),
                     deployment])
    env = graph_env(None)
    env["MRM_IN_NETNS"] = "1"
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    lines: list[str] = []
    t0 = time.monotonic()
    try:
        for line in proc.stdout:
            lines.append(line)
            if "graph up" in line:
                break
            assert time.monotonic() - t0 < 90, "".join(lines)
        time.sleep(1.5)  # let it run
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does to the foreground group
        rest, _ = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    text = "".join(lines) + rest
    assert proc.returncode == 0, text[-4000:]
    assert "interrupted: stopping the graph" in text
    info = json.loads((out / "launch.json").read_text())
    assert set(info["exit_codes"]) == PROCESSES[deployment]
    assert all(code is not None for code in info["exit_codes"].values()), info["exit_codes"]
    meta = yaml.safe_load((out / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts["/mrm/joint_states"] > 100 and counts["/mrm/run_info"] == 1
    assert "tracking RMS" in text  # metrics computed from the kept bag
    assert "bag complete" in text  # every counted cycle message is in the bag, also when interrupted
