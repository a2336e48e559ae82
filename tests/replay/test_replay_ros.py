"""mrm replay through real rclpy: a subscriber in its own process sees the bag, paced, unsafe topics never.

Runs only inside the private network namespace (``bash scripts/in_netns.sh .venv/bin/python -m
pytest tests/replay``). Timing is printed (measured), not asserted beyond "paced, not early".
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from mrm_tools.replay import bag_topics, select_topics

pytestmark = pytest.mark.ros
PROBE_TOPICS = [
    "/clock:rosgraph_msgs/msg/Clock",
    "/mrm/joint_states:sensor_msgs/msg/JointState",
    "/mrm/wrench:geometry_msgs/msg/WrenchStamped",
    "/mrm/run_info:std_msgs/msg/String:latched",
    "/mrm/estop:std_msgs/msg/Bool:latched",
    "/mrm/enable:std_msgs/msg/Bool:latched",
    "/mrm/joint_1/effort_command:sensor_msgs/msg/JointState",
    "/mrm/joint_2/effort_command:sensor_msgs/msg/JointState",
]


def _start_probe(out: Path, env: dict, idle_s: float = 1.0) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "mrm_tools.nodes.replay_probe", str(out), *PROBE_TOPICS, "--idle", str(idle_s),
                             "--max-wait", "25"], env=env)
    deadline = time.monotonic() + 15
    while not Path(str(out) + ".ready").exists():
        assert proc.poll() is None, "probe died"
        assert time.monotonic() < deadline, "probe did not start"
        time.sleep(0.05)
    return proc


def _bag_stamps(bag: Path, topic: str) -> list[int]:
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [t for _, t, _ in reader.messages(conns)]


def _replay(bag: Path, rate: float, env: dict, tmp: Path):
    from mrm_tools.nodes.replay_node import run_replay

    out = tmp / f"probe_{rate:g}.json"
    probe = _start_probe(out, env)
    sel = select_topics(bag_topics(bag))
    stats = run_replay(bag, sel, rate=rate, wait_for=["/mrm/joint_states", "/clock"], delay_s=0.5,
                       log=lambda s: print(s))
    assert probe.wait(timeout=30) == 0
    return stats, json.loads(out.read_text())["messages"]


def _relative_offsets_ms(msgs: list, topic: str, rate: float) -> np.ndarray:
    """Per message: (received − first received) − (stamp − first stamp) / rate [ms]."""
    rows = [(m[1], m[2]) for m in msgs if m[0] == topic]
    recv = np.array([r for r, _ in rows], dtype=float)
    stamp = np.array([s for _, s in rows], dtype=float)
    return ((recv - recv[0]) - (stamp - stamp[0]) / rate) * 1e-6


def test_replay_x1_delivers_the_bag_at_its_pace_without_unsafe_topics(sim_bag, ros_env, tmp_path):
    stats, msgs = _replay(sim_bag, 1.0, ros_env, tmp_path)
    topics = {m[0] for m in msgs}
    assert not topics & {"/mrm/estop", "/mrm/enable", "/mrm/joint_1/effort_command", "/mrm/joint_2/effort_command"}
    assert "/mrm/run_info" in topics
    js = [m for m in msgs if m[0] == "/mrm/joint_states"]
    assert [m[2] for m in js] == _bag_stamps(sim_bag, "/mrm/joint_states")  # every message, in order
    clocks = [m[2] for m in msgs if m[0] == "/clock"]
    assert clocks == sorted(set(_bag_stamps(sim_bag, "/mrm/joint_states")))  # generated from the bag times
    off = _relative_offsets_ms(msgs, "/mrm/joint_states", 1.0)
    pub = stats.offset_percentiles_ms()
    print(f"\nx1: publish − due p50 {pub['p50']:.3f} ms p99 {pub['p99']:.3f} ms max {pub['max']:.3f} ms; "
          f"subscriber |offset| p50 {np.percentile(abs(off), 50):.3f} ms p99 {np.percentile(abs(off), 99):.3f} ms "
          f"max {abs(off).max():.3f} ms")
    span_s = (js[-1][2] - js[0][2]) * 1e-9
    assert stats.wall_s >= span_s  # paced, not faster than recorded...
    assert (js[-1][1] - js[0][1]) * 1e-9 >= span_s - 0.03  # ...also at the subscriber (30 ms slack: scheduling)


def test_replay_x10_is_ten_times_faster_and_complete(sim_bag, ros_env, tmp_path):
    stats, msgs = _replay(sim_bag, 10.0, ros_env, tmp_path)
    js = [m for m in msgs if m[0] == "/mrm/joint_states"]
    assert len(js) == 300
    wall = (js[-1][1] - js[0][1]) * 1e-9
    span = (js[-1][2] - js[0][2]) * 1e-9
    off = _relative_offsets_ms(msgs, "/mrm/joint_states", 10.0)
    print(f"\nx10: {span:.3f} s of bag in {wall:.3f} s; subscriber |offset| p99 {np.percentile(abs(off), 99):.3f} ms")
    assert [m[2] for m in js] == _bag_stamps(sim_bag, "/mrm/joint_states")  # every message, in order
    # Pacing is the publisher's job and is asserted there: ten times faster than recorded, yet not as fast as
    # possible (and well under the ×1 pace). The subscriber's arrival times are printed only: on a loaded CI machine its first message can
    # arrive 140 ms late and the rest in a burst (clean-clone CI: 0.172 s for 0.299 s of bag).
    # (×1 takes at least the span; under CI load the ×10 publisher took up to 0.157 s for 0.299 s of bag)
    assert span / 10 <= stats.wall_s < span * 0.75
