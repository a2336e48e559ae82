"""``mrm can-bench`` end to end (one short process-level run): bag, replayable CAN log, metrics."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import can
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_can_bench_graph_records_bag_and_can_log(tmp_path) -> None:
    out = tmp_path / "run"
    mrm = Path(sys.executable).parent / "mrm"
    port = 45000 + (os.getpid() % 300) * 4
    r = subprocess.run([str(mrm), "can-bench", "nominal", "--duration", "0.3", "--controller", "pd",
                        "--out", str(out), "--port", str(port)], capture_output=True, text=True, timeout=150)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    from rosbags.highlevel import AnyReader

    with AnyReader([out / "bag"]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/mrm/joint_states"] >= 290 and counts["/mrm/joint_2/effort_command"] >= 290
    assert counts["/mrm/human/intention_true"] >= 290 and counts["/mrm/robot_description"] == 1
    frames = list(can.LogReader(str(out / "can.log")))
    syncs = [f for f in frames if f.arbitration_id == 0x010]
    assert len(syncs) == 300
    summary = json.loads((out / "can_bench.json").read_text())
    assert summary["exit_codes"][summary["bridge_process"]] == 0   # lockstep: composed with the controllers
    assert summary["bridge_process"] == "control_graph" and summary["plan"]["composed"]
    assert summary["diagnostics"]["can_bridge"]["values"]["malformed_frames"] == "0"
    # 2 modules + force at 1 kHz ≈ 0.6; heartbeats come at wall-clock rate, so a run slowed by load
    # carries more of them per SYNC (0.72 seen on the loaded CI machine)
    assert 0.5 < summary["can_log"]["load_at_control_rate"] < 0.8
    play = subprocess.run([sys.executable, "-m", "can.player", "-i", "virtual", "-c", "replay", "--ignore-timestamps",
                           str(out / "can.log")], capture_output=True, text=True, timeout=60)
    assert play.returncode == 0, play.stderr[-2000:]
    assert (out / "metrics.json").is_file()


def _commands(bag: Path) -> dict[tuple[int, int], float]:
    import numpy as np

    from mrm_common.bag import read_series

    series = read_series(bag)
    out: dict[tuple[int, int], float] = {}
    for i in (1, 2):
        s = series[f"/mrm/joint_{i}/effort_command"]
        effort = np.asarray(s.fields["effort"], dtype=float).reshape(len(s), -1)[:, 0]
        out.update({(i, int(t)): float(e) for t, e in zip(s.stamp_ns, effort)})
    return out


def test_can_bench_cia402_graph_equals_the_in_process_bench(tmp_path) -> None:
    """The CiA 402 profile as a graph (bridge, emulated drives, players, estimator as processes over the
    loopback bus) in lockstep: every command equals the in-process CiA 402 bench's (same scenario, seed)."""
    mrm = Path(sys.executable).parent / "mrm"
    port = 45000 + (os.getpid() % 300) * 4 + 2
    runs = {}
    for mode in ("graph", "in-process"):
        out = tmp_path / mode
        cmd = [str(mrm), "can-bench", "nominal", "--protocol", "cia402", "--duration", "0.3", "--out", str(out)]
        cmd += ["--port", str(port)] if mode == "graph" else ["--in-process"]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
        assert r.returncode == 0, (mode, r.stdout[-3000:] + r.stderr[-2000:])
        runs[mode] = _commands(out / "bag")
    graph, ref = runs["graph"], runs["in-process"]
    assert len(graph) == len(ref) == 600
    assert set(graph) == set(ref)
    worst = max(abs(graph[k] - ref[k]) for k in ref)
    assert worst <= 1e-9, worst
