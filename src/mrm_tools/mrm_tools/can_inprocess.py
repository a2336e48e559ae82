"""Build the in-process CAN closed loop of a scenario: players + estimator ↔ CanBridgeCore ↔ bus ↔ emulator.

``can_components(scenario)`` returns ``(robot, CanPlant, players, estimator)`` for
``mrm_tools.lockstep.run_scenario`` plus the objects behind it; the bus is the
in-process emulator backend (simulated clock) or, with ``transport="mrm_loopback"``,
a UDP-on-127.0.0.1 bus to an emulator process.
"""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Any

import can

from mrm_common.safety import supervisor_for
from mrm_common.scenario import Scenario
from mrm_hw_bridge.bridge.core import BridgeConfig, CanBridgeCore
from mrm_hw_bridge.can_plant import CanPlant
from mrm_sim.module_emulator.build import emulator_from_scenario
from mrm_sim.module_emulator.bus import EmulatorBus, ManualClock
from mrm_hw_bridge.loop import CanLoop
from mrm_hw_bridge.protocol.bus_description import master_protocol
from mrm_hw_bridge.transport import open_bus
from mrm_tools.lockstep import build

FORCE_ID = 16


@dataclass
class CanRig:
    """Everything of one in-process CAN run."""

    components: tuple
    core: CanBridgeCore
    bus: Any
    loop: CanLoop
    emulator: Any = None
    process: subprocess.Popen | None = None

    def close(self) -> None:
        self.bus.shutdown()
        if self.process is not None:
            self.process.terminate()
            self.process.wait(10)


def can_components(scenario: Scenario, can_log: str | None = None, transport: str = "mrm_emulator",
                   channel: str = "127.0.0.1:47700", protocol: str = "") -> CanRig:
    """The scenario's robot, players and estimator with the plant replaced by the CAN path (enabled);
    ``protocol``: ``mrm``, ``cia402`` or '' (the robot description's)."""
    robot, sourced, players, estimator = build(scenario)
    n = len(robot.modules)
    T = int(round(1e9 / scenario.rate_hz))
    ids = list(range(1, n + 1))
    sup = supervisor_for(scenario, robot, T)
    core = CanBridgeCore(BridgeConfig(ids, FORCE_ID, T), sup, codec=master_protocol(robot, ids, FORCE_ID, protocol))
    if scenario["human"]["force_source"] == "estimated":
        core.wrench_source = sourced.wrench_source     # f̂ from the CAN samples, as can_bridge does
    proc = None
    emu = None
    if transport == "mrm_emulator":
        clock = ManualClock()
        emu = emulator_from_scenario(scenario, ids, FORCE_ID, command_timeout_s=max(0.02, 3 * T * 1e-9),
                                     protocol=protocol)
        bus: can.BusABC | _LoggedBus = EmulatorBus(emulator=emu, clock=clock, log_path=can_log)
        loop = CanLoop(core, bus, clock)
        truth = emu
    else:

        proc = subprocess.Popen([sys.executable, "-m", "mrm_sim.module_emulator.run", "--scenario",
                                 str(scenario.path), "--rate", str(scenario.rate_hz), "--channel", channel,
                                 "--index", "1", "--size", "2", "--timeout", "5.0"])
        bus = open_bus("mrm_loopback", channel, index=0, size=2)
        if can_log:
            bus = _LoggedBus(bus, can.Logger(can_log))
        loop = CanLoop(core, bus, None, feedback_timeout_s=5.0)
        truth = None
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # wait until the emulator process answers
            loop.bus.send(core.codec.sync(0))
            if loop.bus.recv(0.2) is not None:
                break
        time.sleep(0.2)
        while loop.bus.recv(0.05) is not None:
            pass
    loop.open()
    core.set_enable(True)
    plant = CanPlant(loop, truth)
    return CanRig((robot, plant, players, estimator), core, bus, loop, emu, proc)


class _LoggedBus:
    """Wraps a bus and writes every frame sent and received to a python-can logger."""

    def __init__(self, bus: can.BusABC, logger: can.Listener) -> None:
        self._bus, self._log = bus, logger

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self._bus.send(msg, timeout)
        msg.timestamp = time.time()
        self._log(msg)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        m = self._bus.recv(timeout)
        if m is not None:
            self._log(m)
        return m

    @property
    def state(self):
        return getattr(self._bus, "state", None)

    def shutdown(self) -> None:
        self._log.stop()
        self._bus.shutdown()
