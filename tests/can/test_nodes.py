"""Process level (few, < 60 s): can_bridge ↔ mrm_loopback ↔ module_emulator as real rclpy nodes.

Checks joint_states flow, estop → torque-off frames on the bus in the next cycle, and that after
SIGKILL of can_bridge the emulated modules go torque-off within their command timeout (reported).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PY = sys.executable
TIMEOUT_MS = 20.0
TOLERANT = {"feedback_deadline": 0.9, "feedback_loss_cycles": 250}
"""This host is shared and loaded: a late start-up must not latch the modules as lost (not what is tested)."""


STARTED: list[subprocess.Popen] = []


def _start(module: str, params: dict, log: Path, env: dict) -> subprocess.Popen:
    args = [PY, "-m", module, "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    p = subprocess.Popen(args, stdout=open(log, "w"), stderr=subprocess.STDOUT, env=env)
    STARTED.append(p)
    return p


def _wait_for_graph(node, rclpy, topics, seconds: float = 45.0, logs: tuple[Path, ...] = ()) -> None:
    """Until the emulator has its bus open (its publisher exists) and the bridge listens to enable."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if node.count_publishers(topics.HUMAN_INTENTION_TRUE.name) >= 1 and \
                node.count_subscribers(topics.ENABLE.name) >= 1 and node.count_publishers(topics.JOINT_STATES.name) >= 1:
            return
        rclpy.spin_once(node, timeout_sec=0.05)
    raise AssertionError("the CAN nodes did not come up:\n" + "\n".join(
        p.read_text()[-1500:] for p in logs if p.is_file()))


def _start_can_graph(tmp_path: Path, env: dict, port: int) -> tuple[subprocess.Popen, subprocess.Popen, Path]:
    """module_emulator + can_bridge (250 Hz, nominal) on the 127.0.0.1 UDP CAN bus at ``port``:
    (emulator, bridge, CAN log of the bridge); their logs are emu.log and bridge.log in ``tmp_path``."""
    common = {"scenario": "nominal", "rate_hz": 250.0, "channel": f"127.0.0.1:{port}"}
    can_log = tmp_path / "bus.log"
    emu = _start("mrm_sim.nodes.module_emulator",
                 {**common, "interface_args": '"index=1, size=2"', "command_timeout_s": TIMEOUT_MS / 1e3},
                 tmp_path / "emu.log", env)
    bridge = _start("mrm_hw_bridge.nodes.can_bridge",
                    {**common, **TOLERANT, "interface_args": '"index=0, size=2"', "can_log": str(can_log)},
                    tmp_path / "bridge.log", env)
    return emu, bridge, can_log


def _stand_in_players(node, effort) -> tuple[list, object]:
    """Players of joints 1, 2 on ``node``: each joint_states is answered with ``effort(msg, i)`` [N·m]
    for i = 0, 1. Returns (the joint_states received, the enable publisher)."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool

    from mrm_common import topics
    from mrm_common.ros.qos import topic_qos

    cmd_pubs = [node.create_publisher(JointState, topics.EFFORT_COMMAND.for_joint(i).name, 10) for i in (1, 2)]
    enable = node.create_publisher(Bool, topics.ENABLE.name, topic_qos(topics.ENABLE))
    got = []

    def on_js(m):
        got.append(m)
        for i in range(2):
            c = JointState()
            c.header.stamp, c.name, c.effort = m.header.stamp, [f"joint_{i + 1}"], [effort(m, i)]
            cmd_pubs[i].publish(c)

    node.create_subscription(JointState, topics.JOINT_STATES.name, on_js, 10)
    return got, enable


@pytest.fixture(autouse=True)
def _no_leftovers():
    """Whatever happens, no node started here outlives its test."""
    yield
    while STARTED:
        p = STARTED.pop()
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)


def test_graph_estop_and_killed_bridge(tmp_path, ros_env) -> None:
    import rclpy
    from rclpy.node import Node
    from std_msgs.msg import Bool

    from mrm_common import topics
    from mrm_common.ros.qos import topic_qos

    emu, bridge, can_log = _start_can_graph(tmp_path, ros_env, 47000 + (os.getpid() % 500) * 4)
    rclpy.init()
    node = Node("can_test_player")
    try:
        got, enable = _stand_in_players(node, lambda m, i: 0.5 - m.velocity[i])
        estop = node.create_publisher(Bool, topics.ESTOP.name, topic_qos(topics.ESTOP))

        def spin(seconds: float) -> None:
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.01)

        _wait_for_graph(node, rclpy, topics, logs=(tmp_path / "emu.log", tmp_path / "bridge.log"))
        enable.publish(Bool(data=True))  # latched: the bridge starts the run when it sees it
        deadline = time.monotonic() + 30
        while len(got) < 20 and time.monotonic() < deadline:
            spin(0.2)
        assert len(got) >= 20, (tmp_path / "bridge.log").read_text()[-2000:]
        spin(1.5)
        n_before = len(got)
        estop.publish(Bool(data=True))
        estop_wall = time.time()
        spin(0.5)
        assert len(got) > n_before
        os.kill(bridge.pid, signal.SIGKILL)  # the bridge dies without a word
        bridge.wait(10)
        spin(0.2)
        enable.publish(Bool(data=False))
    finally:
        node.destroy_node()
        rclpy.shutdown()
    # estop: the bridge sends torque-off frames when it gets the estop; every later frame is off
    frames = [f for f in can.LogReader(str(can_log)) if 0x200 < f.arbitration_id < 0x280]
    enabled_before = [f for f in frames if f.timestamp < estop_wall and f.data[2] & 1]
    assert enabled_before, "the modules were never enabled: " + (tmp_path / "bridge.log").read_text()[-3000:]
    after = [f for f in frames if f.timestamp >= estop_wall]
    first_off = next(i for i, f in enumerate(after) if f.data[2] & 1 == 0)
    assert all(f.data[2] & 1 == 0 and f.data[0] == f.data[1] == 0 for f in after[first_off:])
    print(f"estop: first torque-off frame {1e3 * (after[first_off].timestamp - estop_wall):.2f} ms after the "
          f"estop publish (T = 4 ms), {first_off} enabled command frames in between")
    assert first_off <= 2 * 2, "more than one cycle of enabled frames after the estop"
    emu.send_signal(signal.SIGINT)
    emu.wait(10)
    log = (tmp_path / "emu.log").read_text()
    assert "Traceback" not in log, log[-3000:]


def test_killed_bridge_leaves_no_torque(tmp_path, ros_env) -> None:
    import rclpy
    from rclpy.node import Node
    from std_msgs.msg import Bool

    from mrm_common import topics

    emu, bridge, can_log = _start_can_graph(tmp_path, ros_env, 47000 + (os.getpid() % 500) * 4 + 2)
    rclpy.init()
    node = Node("can_test_player2")
    try:
        got, enable = _stand_in_players(node, lambda m, i: 0.3)
        _wait_for_graph(node, rclpy, topics, logs=(tmp_path / "emu.log", tmp_path / "bridge.log"))
        enable.publish(Bool(data=True))
        deadline = time.monotonic() + 30
        while len(got) < 20 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        end = time.monotonic() + 1.5
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.01)
        os.kill(bridge.pid, signal.SIGKILL)
        bridge.wait(10)
        time.sleep(0.5)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    emu.send_signal(signal.SIGINT)
    emu.wait(10)
    log = (tmp_path / "emu.log").read_text()
    frames = [f for f in can.LogReader(str(can_log)) if 0x180 < f.arbitration_id < 0x280]
    tail = "\n".join(str(f) for f in frames[-12:])
    assert any(f.arbitration_id == 0x201 and f.data[2] & 1 for f in frames), "never enabled:\n" + tail
    trips = [float(x) for x in re.findall(r"torque off ([0-9.]+) ms after its last valid command", log)]
    lags = [float(x) for x in re.findall(r"noticed ([0-9.]+) ms after the timer", log)]
    print("killed can_bridge: module torque off after", trips, f"ms (timeout {TIMEOUT_MS} ms); the emulator's "
          f"thread noticed the timer ≤ {max(lags, default=0):.1f} ms late")
    # each module torques off after the kill; a loaded machine may also pause the bridge > the timeout
    # before (a trip, then commands resume): extra trips are allowed, a module without one is not
    per_module: dict[int, list[float]] = {}
    for m, t in re.findall(r"module (\d+): command timeout, torque off ([0-9.]+) ms after its last valid command", log):
        per_module.setdefault(int(m), []).append(float(t))
    assert set(per_module) == {1, 2}, log[-3000:] + (tmp_path / "bridge.log").read_text()[-3000:] + tail
    # every module trips exactly the timeout after a last command (the kill), never later than that;
    # under load a command the loopback bus delivered late can be followed by an earlier extra trip
    assert all(any(abs(t - TIMEOUT_MS) <= 0.15 for t in ts) for ts in per_module.values()), per_module
    assert all(t <= TIMEOUT_MS + 0.15 for ts in per_module.values() for t in ts), per_module
    assert max(lags) < 500.0
