"""One process, no ROS: a CanBridgeCore driven cycle by cycle over any python-can bus.

Used by the tests (with the in-process ``EmulatorBus`` and a :class:`ManualClock`)
and by the CAN benchmark. A *controller* is any callable
``(JointStateSample, WrenchSample) -> list[EffortCommand]``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import can

from mrm_common.signals import EffortCommand, JointStateSample, WrenchSample
from mrm_hw_bridge.bridge.core import CanBridgeCore
from mrm_hw_bridge.protocol.backend import FrameIO

Controller = Callable[[JointStateSample, WrenchSample], list[EffortCommand]]


@dataclass
class CycleResult:
    """What one cycle produced."""

    js: JointStateSample
    wr: WrenchSample
    commands: list[can.Message] = field(default_factory=list)
    complete: bool = True


class CanLoop:
    """Runs the bridge core's cycle over ``bus``.

    Args:
        core: the bridge core.
        bus: a python-can bus (``EmulatorBus``, udp_multicast, ...) or anything with its ``send`` and
            ``recv`` (:class:`~mrm_hw_bridge.protocol.backend.FrameIO`; a ``state`` is read if it has one).
        clock: settable clock of the bus (``ManualClock``) for simulated time, or None for wall time.
        feedback_timeout_s: wall-clock wait for a cycle's feedback (real buses only).
    """

    def __init__(self, core: CanBridgeCore, bus: FrameIO, clock=None, feedback_timeout_s: float = 0.5) -> None:
        self.core, self.bus, self.clock = core, bus, clock
        core.clock = self._now
        self.feedback_timeout_s = feedback_timeout_s
        self.period_s = core.config.period_ns * 1e-9
        self._opened = False

    def _now(self) -> float:
        return self.clock() if self.clock is not None else time.monotonic()

    def _send(self, msg: can.Message) -> bool:
        try:
            self.bus.send(msg)
            return True
        except can.CanError:
            self.core.set_bus_off(True)
            return False

    def drain(self, wait_for_sample: bool = False) -> None:
        """Hand every received frame to the core (on a real bus: until the sample is complete or timeout)."""
        deadline = time.monotonic() + self.feedback_timeout_s
        while True:
            timeout = 0.0
            if wait_for_sample and self.clock is None and not self.core.sample_complete():
                timeout = max(0.0, min(0.002, deadline - time.monotonic()))
            msg = self.bus.recv(timeout)
            if msg is None:
                if not wait_for_sample or self.clock is not None or self.core.sample_complete() \
                        or time.monotonic() >= deadline:
                    break
                continue
            self.core.on_frame(msg, self._now())
        state = getattr(self.bus, "state", can.BusState.ACTIVE)
        self.core.note_bus_state(state == can.BusState.ERROR)
        if self.core.bus_off and state == can.BusState.ACTIVE and self.core.sample_complete():
            self.core.set_bus_off(False)

    def open(self) -> None:
        """The protocol's start-up over the bus (CANopen: NMT + SDO configuration); once, before cycle 0."""
        if not self._opened:
            self._opened = True
            self.core.codec.start(self.bus)

    def start(self) -> tuple[JointStateSample, WrenchSample, bool]:
        """First half of a cycle: SYNC(k) → feedback → the cycle's samples (and whether all feedback came)."""
        self.open()
        k = self.core.cycle + 1
        if self.clock is not None:
            self.clock.set(self.core.origin_ns * 1e-9 + k * self.period_s)
        self._send(self.core.begin_cycle())
        self.drain(wait_for_sample=True)
        complete = self.core.sample_complete()
        js, wr = self.core.sample()
        return js, wr, complete

    def finish(self, commands: list[EffortCommand]) -> list[can.Message]:
        """Second half: offer the commands, send the supervisor's command frames, let half a period pass."""
        for cmd in commands:
            self.core.offer_command(cmd)
        frames = self.core.command_frames()
        sent = [f for f in frames if self._send(f)]
        if self.clock is not None:
            self.clock.advance(0.5 * self.period_s)
        self.drain()
        return sent

    def cycle(self, controller: Controller | None) -> CycleResult:
        """SYNC → feedback → controller → command frames, then let half a period pass (timers)."""
        js, wr, complete = self.start()
        cmds = (controller(js, wr) or []) if controller is not None else []
        return CycleResult(js, wr, self.finish(cmds), complete)

    def estop(self) -> list[can.Message]:
        """estop now: latch it and send torque-off frames at once."""
        self.core.set_estop(True)
        frames = self.core.off_frames()
        return [f for f in frames if self._send(f)]
