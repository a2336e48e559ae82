"""In-process CAN closed loop for the tests: FakePlant ↔ ModuleEmulator ↔ EmulatorBus ↔ CanBridgeCore."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from fake_plant import FakePlant
from mrm_common.safety import JointLimits, SafetyConfig, SafetySupervisor
from mrm_common.signals import EffortCommand
from mrm_hw_bridge.bridge.core import BridgeConfig, CanBridgeCore
from mrm_sim.module_emulator.bus import EmulatorBus, ManualClock
from mrm_sim.module_emulator.emulator import ModuleEmulator
from mrm_sim.module_emulator.faults import FaultConfig
from mrm_hw_bridge.loop import CanLoop

RATE_HZ = 1000.0
T = 1.0 / RATE_HZ
LIMIT = 5.0
NODES = [1, 2]
FORCE_ID = 16


@dataclass
class Rig:
    plant: FakePlant
    emu: ModuleEmulator
    bus: EmulatorBus
    clock: ManualClock
    sup: SafetySupervisor
    core: CanBridgeCore
    loop: CanLoop


def make_rig(faults: dict | None = None, n: int = 2, timeout_s: float = 0.02, log_path: str | None = None) -> Rig:
    nodes = list(range(1, n + 1))
    plant = FakePlant(n, T)
    emu = ModuleEmulator(plant, nodes, FORCE_ID, T, [8.0] * n, command_timeout_s=timeout_s,
                         faults=FaultConfig.from_dict(faults))
    clock = ManualClock()
    bus = EmulatorBus(emulator=emu, clock=clock, log_path=log_path)
    limits = JointLimits(np.full(n, LIMIT), np.full(n, 5.0), np.full(n, -3.0), np.full(n, 3.0), np.full(n, 0.5))
    sup = SafetySupervisor(limits, SafetyConfig(period_ns=int(T * 1e9)))
    core = CanBridgeCore(BridgeConfig(nodes, FORCE_ID, int(T * 1e9)), sup)
    rig = Rig(plant, emu, bus, clock, sup, core, CanLoop(core, bus, clock))
    weakref.finalize(rig, bus.shutdown)
    return rig


def pd(target: np.ndarray, kp: float = 20.0, kd: float = 2.0):
    def control(js, wr):
        e = js.position - target
        u = -kp * e - kd * js.velocity
        return [EffortCommand(js.stamp_ns, i + 1, float(u[i])) for i in range(len(u))]
    return control
