"""One emulated joint module: state machine, command checks, module-side command timeout.

States (``ModuleState``): BOOT → READY after the first SYNC; READY → ENABLED on a
valid command with Enable = 1 and Mode = TORQUE; ENABLED → READY on Enable = 0,
Mode = OFF or a command timeout; FAULT (sensor fault, injected) → READY only
on Mode = FAULT_RESET. Torque is applied only in ENABLED (current mode, no
inner τ_s loop), clipped to the module's rated torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mrm_hw_bridge.protocol.dbc import CYCLE_ECHO_MODULO, ErrorCode, Mode, ModuleState


@dataclass
class ModuleEvent:
    """Something a module did (for error reports, heartbeats and the test/bench report).

    Attributes:
        time_s: emulator clock [s].
        node: node id.
        what: ``boot``, ``state``, ``timeout``, ``fault``, ``rejected`` ...
        code: error code to report (NONE = none).
        detail: free text (e.g. ``"ENABLED->READY"``).
    """

    time_s: float
    node: int
    what: str
    code: ErrorCode = ErrorCode.NONE
    detail: str = ""
    state: ModuleState = ModuleState.BOOT


@dataclass
class EmulatedModule:
    """One module's firmware state.

    Attributes:
        node: CAN node id.
        rated_torque: the module's own torque limit at the output [N·m].
        command_timeout_s: wall-clock timeout of the last valid command [s].
        stale_cycles: a command for a cycle this many SYNCs old (or older) is ignored.
        timeout_cycles: the same timeout in SYNC cycles (emulated time): no valid command for
            this many cycles → torque off.
    """

    node: int
    rated_torque: float
    command_timeout_s: float = 0.02
    stale_cycles: int = 2
    timeout_cycles: int = 20
    state: ModuleState = ModuleState.BOOT
    torque: float = 0.0
    command_cycle: int | None = None
    last_command_s: float | None = None
    events: list[ModuleEvent] = field(default_factory=list)
    late_commands: int = 0
    rejected_commands: int = 0
    clipped_commands: int = 0
    boot_count: int = 1
    boot_cycle: int | None = None
    detect_lag_s: list[float] = field(default_factory=list)
    """How much later than the firmware timer the emulator noticed each wall-clock timeout [s]."""
    timeouts: list[tuple[float, float]] = field(default_factory=list)
    """(time of the last valid command [s] or NaN, time the watchdog turned torque off [s])."""

    def _set_state(self, new: ModuleState, now_s: float, code: ErrorCode = ErrorCode.NONE, what: str = "state") -> None:
        if what == "timeout":
            self.timeouts.append((self.last_command_s if self.last_command_s is not None else math.nan, now_s))
        if new != self.state or code != ErrorCode.NONE:
            self.events.append(ModuleEvent(now_s, self.node, what, code, f"{self.state.name}->{new.name}", new))
        self.state = new
        if new != ModuleState.ENABLED:
            self.torque = 0.0

    def reboot(self, now_s: float, cycle: int | None = None) -> None:
        """Power-cycle / watchdog reset at SYNC ``cycle``: BOOT (for that cycle), torque off, command forgotten."""
        self.boot_count += 1
        self.boot_cycle = cycle
        self.command_cycle = None
        self.last_command_s = None
        self._set_state(ModuleState.BOOT, now_s, ErrorCode.RESET, "boot")

    def fault(self, now_s: float, code: ErrorCode) -> None:
        """Enter FAULT (torque off) with an error report."""
        self._set_state(ModuleState.FAULT, now_s, code, "fault")

    def on_sync(self, cycle: int, now_s: float) -> None:
        """A SYNC for ``cycle`` arrived: finish booting, time out an old command."""
        if self.state == ModuleState.BOOT and (self.boot_cycle is None or cycle > self.boot_cycle):
            self._set_state(ModuleState.READY, now_s)
        if self.state == ModuleState.ENABLED and (
                self.command_cycle is None or cycle - self.command_cycle > self.timeout_cycles):
            self._set_state(ModuleState.READY, now_s, ErrorCode.COMMAND_TIMEOUT, "timeout")

    def on_command(self, values: dict[str, float], cycle: int, now_s: float) -> None:
        """A decoded command (counters already checked); ``cycle`` is the module's current SYNC cycle."""
        age = (cycle - int(values["CycleEcho"])) % CYCLE_ECHO_MODULO
        if age >= CYCLE_ECHO_MODULO // 2:
            age = 0  # for a cycle whose SYNC this module missed: it is the newest command
        if age >= self.stale_cycles:
            self.rejected_commands += 1
            return
        if age == 1:
            self.late_commands += 1
        self.last_command_s = now_s
        self.command_cycle = cycle - age
        mode, enable = int(values["Mode"]), bool(values["Enable"])
        if mode == Mode.FAULT_RESET:
            if self.state == ModuleState.FAULT:
                self._set_state(ModuleState.READY, now_s, ErrorCode.NONE, "fault_reset")
            return
        if self.state in (ModuleState.BOOT, ModuleState.FAULT):
            return
        if not enable or mode == Mode.OFF:
            self._set_state(ModuleState.READY, now_s)
            return
        tau = float(values["TorqueSetpoint"])
        if not math.isfinite(tau):
            self.rejected_commands += 1
            return
        if abs(tau) > self.rated_torque:
            self.clipped_commands += 1
            tau = math.copysign(self.rated_torque, tau)
        self._set_state(ModuleState.ENABLED, now_s)
        self.torque = tau

    def check_timeout(self, now_s: float) -> None:
        """Module-side watchdog: no valid command for ``command_timeout_s`` → torque off (READY).

        The firmware's timer fires at ``last command + timeout``; the emulator notices it at its
        next poll (``now_s``, later by the host's scheduling) and books the trip at the timer's
        instant. Every frame is handled after this check, so no plant step uses the torque after it.
        """
        if self.state != ModuleState.ENABLED:
            return
        if self.last_command_s is None:
            self._set_state(ModuleState.READY, now_s, ErrorCode.COMMAND_TIMEOUT, "timeout")
        elif now_s - self.last_command_s > self.command_timeout_s:
            fire_at = self.last_command_s + self.command_timeout_s
            self.detect_lag_s.append(now_s - fire_at)
            self._set_state(ModuleState.READY, fire_at, ErrorCode.COMMAND_TIMEOUT, "timeout")

    def bus_lost(self, now_s: float) -> None:
        """The module's controller went bus-off: it can receive nothing, so torque off now."""
        if self.state == ModuleState.ENABLED:
            self._set_state(ModuleState.READY, now_s, ErrorCode.BUS_OFF_RECOVERED, "bus_off")
