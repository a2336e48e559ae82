"""Process level (few, < 60 s): can_bridge ↔ mrm_loopback ↔ module_emulator as real rclpy nodes.

Checks joint_states flow, estop → torque-off frames on the bus in the next cycle, and that after
SIGKILL of can_bridge the emulated modules go torque-off within their command timeout (reported).
"""

from __future__ import annotations

import json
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


def _stand_ins(tmp_path: Path, env: dict, bridge: subprocess.Popen, mode: str) -> dict:
    """Stand-in players (``stand_in_probe.py``, their own process): enable, ``mode`` = ``estop`` also
    estops, then they SIGKILL the bridge. Returns their RESULT."""
    probe = subprocess.run([PY, str(Path(__file__).with_name("stand_in_probe.py")), str(bridge.pid), mode,
                            str(tmp_path / "emu.log"), str(tmp_path / "bridge.log")],
                           env=env, capture_output=True, text=True, timeout=150)
    line = next((x for x in probe.stdout.splitlines() if x.startswith("RESULT ")), None)
    assert line is not None, f"stand-in players: exit {probe.returncode}\n{probe.stdout[-2000:]}\n{probe.stderr[-3000:]}"
    out = json.loads(line[7:])
    assert out["graph_up"], "the CAN nodes did not come up:\n" + out.get("logs", "")
    bridge.wait(10)
    return out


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
    emu, bridge, can_log = _start_can_graph(tmp_path, ros_env, 47000 + (os.getpid() % 500) * 4)
    r = _stand_ins(tmp_path, ros_env, bridge, "estop")
    assert r["joint_states_before"] >= 20, (tmp_path / "bridge.log").read_text()[-2000:]
    assert r["joint_states_after_estop"] > 0
    estop_wall = r["estop_wall"]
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
    emu, bridge, can_log = _start_can_graph(tmp_path, ros_env, 47000 + (os.getpid() % 500) * 4 + 2)
    _stand_ins(tmp_path, ros_env, bridge, "timeout")
    time.sleep(0.5)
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
