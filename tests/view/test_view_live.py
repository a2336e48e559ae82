"""Acceptance (issue 14): a WebSocket client on `mrm launch --view` during a real-time run sees the
advertised channels and schemas, ≥ 30 Hz of joint states, transforms and force, transforms that put
the handle where forward kinematics puts it, and a force arrow equal to `wrench`."""

from __future__ import annotations

import os
import random
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "graph"))
from graph_support import PYTHON, probe_result, run_in_private_netns  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
PROBE = Path(__file__).parent / "probes" / "live_view.py"


def _probe(tmp_path, duration_s: float) -> dict:
    port = random.randint(20000, 30000)
    r = probe_result(run_in_private_netns([PYTHON, str(PROBE), str(tmp_path / "run"), str(duration_s), str(port)],
                                          timeout=240))
    assert r["exit"] == 0, r["log_tail"]
    return r


def test_live_view_is_fed_by_the_recorders_relay(tmp_path):
    """Not a rate: the cyclic topics reach the view over the recorder's relay (no DDS reader in the
    loop), every relayed frame is exact, and the recorder dropped at most a few of them."""
    r = _probe(tmp_path, 4.0)   # the run does not wait for the view: a slow start misses the beginning
    assert r["channels"]["/mrm/joint_states"] == ["cdr", "sensor_msgs/msg/JointState"]
    assert int(r["view_diagnostics"]["relayed"]) > 100, r["view_diagnostics"]
    assert int(r["recorder_diagnostics"]["view_relay_forwarded"]) > 100, r["recorder_diagnostics"]
    assert r["tf_checked"] > 10 and r["tf_max_err"] <= 1e-9
    assert r["arrow_checked"] > 10 and r["arrow_max_err"] <= 1e-6


@pytest.mark.skipif(os.environ.get("MRM_VIEW_LIVE_TEST") != "1",
                    reason="opt-in measurement (MRM_VIEW_LIVE_TEST=1): a rate, which the rest of a suite running "
                           "beside it on 2 cores decides as much as the code (docs/viewing.md)")
def test_live_view_of_a_real_time_run(tmp_path):
    r = _probe(tmp_path, 3.0)
    ch = r["channels"]
    assert ch["/tf"] == ["protobuf", "foxglove.FrameTransforms"]
    assert ch["/mrm/view/markers"] == ["protobuf", "foxglove.SceneUpdate"]
    assert ch["/mrm/joint_states"] == ["cdr", "sensor_msgs/msg/JointState"]
    assert ch["/mrm/wrench"] == ["cdr", "geometry_msgs/msg/WrenchStamped"]
    for topic in ("/mrm/joint_states", "/tf", "/mrm/wrench", "/mrm/view/markers"):
        assert r["rates"][topic] >= 30.0, (topic, r["rates"])
    assert r["counts"]["/mrm/robot_description"] >= 1 and r["counts"]["/diagnostics"] >= 1
    assert r["tf_checked"] > 50 and r["tf_max_err"] <= 1e-9
    assert r["arrow_checked"] > 50 and r["arrow_max_err"] <= 1e-6
