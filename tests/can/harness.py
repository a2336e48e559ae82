"""In-process CAN closed loop for the tests: FakePlant ↔ ModuleEmulator ↔ EmulatorBus ↔ CanBridgeCore,
for either module protocol (``mrm``: the DBC codec; ``cia402``: emulated CiA 402 drives and the master)."""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from fake_plant import FakePlant
from mrm_common.safety import JointLimits, SafetyConfig, SafetySupervisor
from mrm_common.signals import EffortCommand
from mrm_hw_bridge.bridge.core import BridgeConfig, CanBridgeCore
from mrm_hw_bridge.loop import CanLoop
from mrm_hw_bridge.protocol.bus_description import bus_description
from mrm_hw_bridge.protocol.cia402.emulated import Cia402Emulated
from mrm_hw_bridge.protocol.cia402.master import Cia402Master
from mrm_sim.module_emulator.bus import EmulatorBus, ManualClock
from mrm_sim.module_emulator.emulator import ModuleEmulator
from mrm_sim.module_emulator.faults import FaultConfig

RATE_HZ = 1000.0
T = 1.0 / RATE_HZ
LIMIT = 5.0
NODES = [1, 2]
FORCE_ID = 16
GEAR = 100.0
RES = 2 * np.pi / 2**19
PROTOCOLS = ("mrm", "cia402")


def fake_robot(n: int):
    """A CiA 402 robot-description stand-in: n modules, γ = 100, 19-bit output encoder, 8 N·m effort limit."""
    mod = SimpleNamespace(gear_ratio=GEAR, effort_limit=8.0, sensors=SimpleNamespace(encoder_resolution=RES))
    return SimpleNamespace(modules=[mod] * n, raw={"can": {"protocol": "cia402"}})


@dataclass
class Rig:
    plant: FakePlant
    emu: ModuleEmulator
    bus: EmulatorBus
    clock: ManualClock
    sup: SafetySupervisor
    core: CanBridgeCore
    loop: CanLoop
    master: Cia402Master | None = None
    """CiA 402 only: the bridge's master and the emulated drives."""
    drives: Cia402Emulated | None = None


def make_rig(faults: dict | None = None, n: int = 2, timeout_s: float = 0.02, log_path: str | None = None,
             protocol: str = "mrm", start: bool = True) -> Rig:
    """The loop of ``n`` modules at 1 kHz, the supervisor limiting every joint to ±LIMIT N·m;
    ``cia402``: the drives are started (NMT, SDO configuration) unless ``start`` is False."""
    nodes = list(range(1, n + 1))
    plant = FakePlant(n, T)
    master = drives = None
    if protocol == "cia402":
        bus_desc = bus_description(fake_robot(n))
        drives = Cia402Emulated(nodes, FORCE_ID, bus_desc)
        master = Cia402Master(nodes, FORCE_ID, bus_desc)
    elif protocol != "mrm":
        raise ValueError(f"protocol {protocol!r}: one of {PROTOCOLS}")
    emu = ModuleEmulator(plant, nodes, FORCE_ID, T, [8.0] * n, command_timeout_s=timeout_s,
                         faults=FaultConfig.from_dict(faults), protocol=drives)
    clock = ManualClock()
    bus = EmulatorBus(emulator=emu, clock=clock, log_path=log_path)
    limits = JointLimits(np.full(n, LIMIT), np.full(n, 5.0), np.full(n, -3.0), np.full(n, 3.0), np.full(n, 0.5))
    sup = SafetySupervisor(limits, SafetyConfig(period_ns=int(T * 1e9)))
    core = CanBridgeCore(BridgeConfig(nodes, FORCE_ID, int(T * 1e9)), sup, codec=master)
    loop = CanLoop(core, bus, clock)
    if master is not None and start:
        loop.open()
    rig = Rig(plant, emu, bus, clock, sup, core, loop, master, drives)
    weakref.finalize(rig, bus.shutdown)
    return rig


def pd(target: np.ndarray, kp: float = 20.0, kd: float = 2.0):
    def control(js, wr):
        e = js.position - target
        u = -kp * e - kd * js.velocity
        return [EffortCommand(js.stamp_ns, i + 1, float(u[i])) for i in range(len(u))]
    return control
