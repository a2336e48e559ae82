"""``mrm bench`` section ``can``: bus load from recorded CAN logs vs theory, and the bench transport's rate.

1. For 2, 3 and 7 modules at 500 Hz and 1 kHz (1 Mbit/s classic CAN) the in-process
   emulator (real plant) runs the protocol with a PD loop and writes a .blf log;
   the log is read back and every frame's exact length (stuffing included) summed.
   Theory: SYNC + n·(feedback + command) + force frame per cycle, without stuffing
   and with worst-case stuffing; heartbeats (10 Hz per node) come on top.
2. The highest rate at which 7 modules fit under 70 % load (measured bits/cycle and worst case).
3. The highest loop rate the bench transport sustains: bridge core in this process ↔
   ``mrm_loopback`` (UDP on 127.0.0.1) ↔ emulator process, next SYNC as soon as the
   commands are out (null plant = transport alone; scenario plant = the bench).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import can
import numpy as np

from mrm_common.safety import JointLimits, SafetyConfig, SafetySupervisor, limits_from_robot
from mrm_common.scenario import load_scenario
from mrm_common.signals import EffortCommand
from mrm_description.robot_spec import load_robot
from mrm_hw_bridge.bridge.core import BridgeConfig, CanBridgeCore
from mrm_hw_bridge.loop import CanLoop
from mrm_hw_bridge.protocol.bus_description import master_protocol
from mrm_hw_bridge.protocol.busload import cycle_bits, cycle_bits_cia402, frame_bits
from mrm_hw_bridge.transport import open_bus
from mrm_sim.module_emulator.build import emulator_from_scenario
from mrm_sim.module_emulator.bus import EmulatorBus, ManualClock

BITRATE = 1_000_000
ROBOTS = {2: "robots/planar2.yaml", 3: "robots/chain3.yaml", 7: "robots/chain7.yaml"}


def _pd(n: int):
    state = {"q0": None}

    def control(js, wr):
        if state["q0"] is None:
            state["q0"] = js.position.copy()
        u = -20.0 * (js.position - state["q0"]) - 1.0 * js.velocity
        return [EffortCommand(js.stamp_ns, i + 1, float(u[i])) for i in range(n)]
    return control


def _rig(n: int, rate: float, log_path: str | None, clock, protocol: str = "mrm"):
    sc = load_scenario("nominal", {"robot": ROBOTS[n], "control.rate_hz": rate, "initial_q": None})
    robot = load_robot(sc.robot_path)
    emu = emulator_from_scenario(sc, force_id=16, protocol=protocol)
    bus = EmulatorBus(emulator=emu, clock=clock, log_path=log_path)
    T = int(round(1e9 / rate))
    sup = SafetySupervisor(limits_from_robot(robot), SafetyConfig(period_ns=T))
    ids = list(range(1, n + 1))
    core = CanBridgeCore(BridgeConfig(ids, 16, T, BITRATE), sup, codec=master_protocol(robot, ids, 16, protocol))
    loop = CanLoop(core, bus, clock)
    loop.open()
    return bus, core, loop


def bus_load_rows(quick: bool, protocol: str = "mrm") -> list[dict]:
    """Bus load per module count and rate for one module protocol (``mrm`` or ``cia402``)."""
    cia = protocol == "cia402"
    theory = cycle_bits_cia402 if cia else cycle_bits

    rows = []
    duration = 0.2 if quick else 1.0
    per_cycle_7 = 0.0  # the largest measured bits per cycle with 7 modules
    with tempfile.TemporaryDirectory() as tmp:
        for n in (2, 3, 7):
            for rate in (500.0, 1000.0):
                log = str(Path(tmp) / f"bus_{n}_{int(rate)}.blf")
                clock = ManualClock()
                bus, core, loop = _rig(n, rate, log, clock, protocol)
                core.set_enable(True)
                cycles = int(duration * rate)
                ctl = _pd(n)
                for _ in range(cycles):
                    loop.cycle(ctl)
                bus.shutdown()
                frames = [f for f in can.LogReader(log) if not 0x580 < f.arbitration_id < 0x680]  # no start-up SDO
                bits = sum(frame_bits(f) for f in frames if not f.is_error_frame)
                cyc_ids = {0x080 if cia else 0x010} | {0x180 + i for i in range(1, n + 1)} | \
                    {0x200 + i for i in range(1, n + 1)} | {0x290} | ({0x280 + i for i in range(1, n + 1)} if cia else set())
                cyc_bits = sum(frame_bits(f) for f in frames if f.arbitration_id in cyc_ids) / cycles
                span = cycles / rate
                rows.append({
                    "section": "can", "case": f"{protocol} load {n} mod @ {rate:.0f} Hz",
                    "load_%": 100 * bits / (span * BITRATE),
                    "theory_%": 100 * theory(n) * rate / BITRATE,
                    "worst_%": 100 * theory(n, worst=True) * rate / BITRATE,
                    "bits/cycle": cyc_bits,
                    "note": f"{len(frames)} frames in .blf, all incl. heartbeats",
                })
                if n == 7:
                    per_cycle_7 = max(per_cycle_7, cyc_bits)
    worst7 = theory(7, worst=True)
    rows.append({"section": "can", "case": f"{protocol} 7 mod: max rate < 70 % load", "bits/cycle": per_cycle_7,
                 "rate_hz": 0.7 * BITRATE / per_cycle_7 if per_cycle_7 > 0 else float("nan"),
                 "note": f"measured stuffing; worst-case stuffing: {0.7 * BITRATE / worst7:.0f} Hz"})
    return rows


def transport_rows(quick: bool) -> list[dict]:
    rows = []
    cycles = 300 if quick else 2000
    for plant in ("null", "scenario"):
        port = 46000 + (os.getpid() % 400) * 4 + (0 if plant == "null" else 2)
        chan = f"127.0.0.1:{port}"
        proc = subprocess.Popen([sys.executable, "-m", "mrm_sim.module_emulator.run", "--plant", plant,
                                 "--channel", chan, "--index", "1", "--size", "2", "--modules", "2",
                                 "--seconds", "120"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        bus = open_bus("mrm_loopback", chan, index=0, size=2)
        try:
            n = 2
            T = 1_000_000
            lim = JointLimits(np.full(n, 5.0), np.full(n, 10.0), np.full(n, -4.0), np.full(n, 4.0), np.full(n, 0.1))
            core = CanBridgeCore(BridgeConfig([1, 2], 16, T), SafetySupervisor(lim, SafetyConfig(period_ns=T)))
            loop = CanLoop(core, bus, None, feedback_timeout_s=0.05)
            core.set_enable(True)
            ctl = _pd(n)
            deadline = time.monotonic() + 20
            while not core.sample_complete() and time.monotonic() < deadline:  # wait for the emulator process
                loop.cycle(ctl)
            lat = []
            incomplete = 0
            t0 = time.perf_counter()
            for _ in range(cycles):
                t = time.perf_counter()
                r = loop.cycle(ctl)
                lat.append(time.perf_counter() - t)
                incomplete += not r.complete
            wall = time.perf_counter() - t0
        finally:
            bus.shutdown()
            proc.terminate()
            proc.wait(10)
        lat_us = np.array(lat) * 1e6
        rows.append({"section": "can", "case": f"mrm_loopback, {plant} plant", "rate_hz": cycles / wall,
                     "p50_us": float(np.percentile(lat_us, 50)), "p99_us": float(np.percentile(lat_us, 99)),
                     "note": f"2 mod, SYNC→feedback→commands back to back; {incomplete} incomplete"})
    return rows


def log_summary(path: Path, rate_hz: float, bitrate: int = BITRATE) -> dict:
    """Frames and bus load of a recorded CAN log (exact stuffed bit counts)."""
    frames = [f for f in can.LogReader(str(path)) if not f.is_error_frame]
    if len(frames) < 2:
        return {"frames": len(frames)}
    span = frames[-1].timestamp - frames[0].timestamp
    bits = sum(frame_bits(f) for f in frames)
    syncs = sum(1 for f in frames if f.arbitration_id == 0x010) or \
        sum(1 for f in frames if f.arbitration_id == 0x080 and f.dlc <= 1)  # mrm SYNC, else the CANopen SYNC
    return {"frames": len(frames), "sync_frames": syncs, "span_s": span, "bits": bits,
            "bits_per_cycle": bits / max(syncs, 1),
            "load_at_control_rate": bits / max(syncs, 1) * rate_hz / bitrate,
            "load_wall_clock": bits / (span * bitrate) if span > 0 else float("nan")}


def run(quick: bool = False) -> list[dict]:
    """Benchmark rows (see module docstring)."""
    return bus_load_rows(quick) + bus_load_rows(quick, "cia402") + transport_rows(quick)
