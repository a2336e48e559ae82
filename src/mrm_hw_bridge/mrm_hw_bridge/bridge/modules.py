"""What the bridge knows about each module: reported state, the enable latch, feedback freshness."""

from __future__ import annotations

from dataclasses import dataclass, field

from mrm_hw_bridge.protocol.dbc import ErrorCode, ModuleState


@dataclass
class ModuleView:
    """The bridge's view of one module.

    Attributes:
        node: CAN node id.
        joint_index: 1-based joint it drives.
        state: last state the module reported (None before any frame).
        latched: True while the module must stay disabled until an explicit enable.
        latch_reason: why (``reset``, ``fault``, ``timeout``, ``lost``, ``bus_off``, ``dropped_out``).
        latched_at_cycle: cycle the latch was set.
        fault_reset_pending: send FAULT_RESET (after an enable) until it reports READY.
        position, velocity, effort: newest feedback [rad, rad/s, N·m].
        fresh_cycle: cycle of the newest feedback.
        missing_cycles: consecutive cycles without feedback.
        sent_enable: the last command frame had Enable = 1.
        last_error: last error code reported.
    """

    node: int
    joint_index: int
    state: ModuleState | None = None
    latched: bool = False
    latch_reason: str = ""
    latched_at_cycle: int | None = None
    fault_reset_pending: bool = False
    position: float = float("nan")
    velocity: float = float("nan")
    effort: float = float("nan")
    fresh_cycle: int | None = None
    missing_cycles: int = 0
    sent_enable: bool = False
    last_error: ErrorCode = ErrorCode.NONE
    counters: dict[str, int] = field(default_factory=lambda: {"feedback": 0, "late": 0, "missing": 0, "errors": 0,
                                                               "resets": 0})

    def latch(self, reason: str, cycle: int) -> None:
        """Keep this module disabled until the next explicit enable."""
        if not self.latched:
            self.latched, self.latch_reason, self.latched_at_cycle = True, reason, cycle

    def report(self, state: ModuleState, cycle: int) -> None:
        """A state report (feedback, heartbeat or error frame): detect resets, faults and drop-outs."""
        prev = self.state
        self.state = state
        if state == ModuleState.BOOT:
            if prev is not None and prev != ModuleState.BOOT:  # a (re)boot after it was up; repeated BOOT
                self.counters["resets"] += 1                      # heartbeats of a booting module are no reset
                self.latch("reset", cycle)
        elif state == ModuleState.FAULT:
            if not self.fault_reset_pending:
                self.latch("fault", cycle)
        elif prev == ModuleState.ENABLED and state == ModuleState.READY and self.sent_enable:
            self.latch("dropped_out", cycle)  # module-side timeout or any torque-off we did not ask for
