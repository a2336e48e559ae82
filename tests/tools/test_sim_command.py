"""`mrm sim` end to end: bag (read back with rosbags), metrics.json, figures; commands equal the run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from mrm_common.scenario import load_scenario
from mrm_tools.lockstep import run_scenario

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def sim_out(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "run"
    cmd = [sys.executable, "-m", "mrm_tools.cli", "sim", "nominal", "--duration", "1.0", "--out", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr + res.stdout
    assert "tracking RMS vs q̂" in res.stdout and "× real time" in res.stdout
    return out


def test_outputs_exist(sim_out: Path):
    m = json.loads((sim_out / "metrics.json").read_text())
    assert m["finite"] and len(m["track_rms_mrad"]) == 2
    assert (sim_out / "bag" / "metadata.yaml").is_file()
    pngs = sorted(p.name for p in (sim_out / "figures").glob("*.png"))
    assert {"intention.png", "tracking_error.png", "torque.png", "force.png"} <= set(pngs)


def test_bag_has_every_contract_topic_and_the_run_commands(sim_out: Path):
    ts = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([sim_out / "bag"], default_typestore=ts) as reader:
        topics = {c.topic: c for c in reader.connections}
        for name in ["/mrm/joint_states", "/mrm/wrench", "/mrm/intention", "/mrm/intention_cartesian",
                     "/mrm/joint_1/player_state", "/mrm/joint_2/effort_command", "/mrm/joint_1/critic",
                     "/mrm/estop", "/mrm/enable", "/mrm/robot_description", "/mrm/run_info", "/diagnostics",
                     "/clock", "/mrm/human/intention_true", "/mrm/human/force_true"]:
            assert name in topics, name
        cmds = [[], []]
        for conn, _t, raw in reader.messages([topics["/mrm/joint_1/effort_command"], topics["/mrm/joint_2/effort_command"]]):
            m = reader.deserialize(raw, conn.msgtype)
            cmds[int(m.name[0].split("_")[1]) - 1].append(m.effort[0])
    # An independent in-process run with the same scenario and seed commands the same torques.
    sc = load_scenario("nominal", overrides={"duration_s": 1.0, "settle_s": 0.0})
    run = run_scenario(sc, true_intention_ik=lambda z, q: q)
    np.testing.assert_allclose(np.array(cmds).T, run.series.effort, rtol=0, atol=1e-12)


def test_bag_series_reproduces_the_run_metrics(sim_out: Path):
    """Metrics from the bag (measured signals) agree with the in-process metrics (true signals)."""
    from mrm_tools.bag_series import series_from_bag
    from mrm_tools.metrics import compute_metrics

    direct = json.loads((sim_out / "metrics.json").read_text())
    s = series_from_bag(sim_out / "bag")
    assert s.n == 2 and s.q_true is not None and len(s.weights) == 2
    m = compute_metrics(s)
    np.testing.assert_allclose(m["chattering_nm_per_s"], direct["chattering_nm_per_s"], rtol=1e-9)
    np.testing.assert_allclose(m["track_rms_mrad"], direct["track_rms_mrad"], rtol=0.05, atol=0.02)
    np.testing.assert_allclose(m["true_rms_mrad"], direct["true_rms_mrad"], rtol=0.05, atol=0.05)
    # the bag carries the true force (human/force_true): the force metrics are the run's own
    assert s.meta["force_source"] == "true"
    assert m["force_rms_n"] == pytest.approx(direct["force_rms_n"], rel=1e-12)
    assert m["force_comfort_fraction"] == pytest.approx(direct["force_comfort_fraction"], abs=1e-12)
