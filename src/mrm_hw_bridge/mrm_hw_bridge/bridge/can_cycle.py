"""CanCycle: can_bridge's :class:`~mrm_common.bridge_cycle.BridgeCycle` on a python-can bus (ROS-free).

One cycle k: drain what arrived, send SYNC(k), wait for the modules' feedback (at most
``wait_s``; in lockstep with a burst limit, see :data:`LOCKSTEP_BURST_S`), sample and hand the
sample to the node's ``sink``. The command frames of cycle k go out as soon as every player's
t_k command is in (:meth:`commands_ready`), at the latest when the next cycle starts (the
supervisor then holds a late command within its lifetime). A cycle the bridge missed (its timer
was late) sends no SYNC (:meth:`CanBridgeCore.skip_cycle`): the modules step the plant for it
when the next SYNC arrives, so the run keeps wall time.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import can

from mrm_common.bridge_cycle import BridgeCycle
from mrm_common.signals import EffortCommand, JointStateSample, WrenchSample
from mrm_hw_bridge.transport import TxStats, send_frame
from mrm_hw_bridge.bridge.core import CanBridgeCore

LOCKSTEP_BURST_S = 0.02
"""Lockstep with a finite feedback wait: after the cycle's first feedback frame the rest must follow
within this time [s] (the modules answer a SYNC together: what is missing then was lost)."""


class CanCycle(BridgeCycle):
    """The CAN bridge's cycle over ``bus``.

    Args:
        core: the frame/sample/supervisor logic.
        bus: an open python-can bus.
        n_cycles: cycles of the run.
        sink: ``sink(js, wr)`` publishes a cycle's sample (the node's publishers).
        log: a python-can logger (``can.Logger``) of every frame, or None.
        burst: limit the feedback wait to :data:`LOCKSTEP_BURST_S` after the first frame.
        on_bus_error: called with the text when a send fails (bus-off).
    """

    def __init__(self, core: CanBridgeCore, bus: can.BusABC, n_cycles: int, sink: Callable, log=None,
                 burst: bool = False, on_bus_error: Callable[[str], None] = lambda text: None) -> None:
        self.core, self.bus, self.sink, self.log = core, bus, sink, log
        self.supervisor = core.supervisor
        self.period_ns = core.config.period_ns
        self.n_cycles = int(n_cycles)
        self.tx = TxStats()  # full transmit queue: retries and drops (no bus-off)
        self.burst = burst
        self.on_bus_error = on_bus_error
        self.sent_this_cycle = True
        self.last_sample: tuple[JointStateSample, WrenchSample] | None = None

    @property
    def cycle(self) -> int:
        return self.core.cycle

    @property
    def origin_ns(self) -> int:  # type: ignore[override]
        return self.core.origin_ns

    # ------------------------------------------------------------------ bus
    def send(self, msg: can.Message) -> None:
        try:
            if not send_frame(self.bus, msg, self.tx):  # queue full after the retries: dropped, counted
                if self.tx.dropped == 1 or self.tx.dropped % 1000 == 0:
                    self.on_bus_error(f"CAN transmit queue full: frame 0x{msg.arbitration_id:03x} dropped "
                                      f"({self.tx.dropped} so far; raise txqueuelen, docs/can.md)")
                return
        except can.CanError as exc:
            if not self.core.bus_off:
                self.on_bus_error(f"CAN send failed ({exc}): bus-off, all modules torque off until enable")
            self.core.set_bus_off(True)
            return
        if self.log is not None:
            msg.timestamp = time.time()
            self.log(msg)

    def drain(self, until: float | None) -> None:
        """Feed received frames to the core until the sample is complete or ``until`` (monotonic) passes
        (None: only what is there now)."""
        burst = LOCKSTEP_BURST_S if self.burst else None
        while True:
            wait = 0.0 if until is None or self.core.sample_complete() else max(0.0, until - time.monotonic())
            msg = self.bus.recv(wait)
            if msg is None:
                if until is None or self.core.sample_complete() or time.monotonic() >= until:
                    break
                continue
            if self.log is not None:
                self.log(msg)
            dec = self.core.on_frame(msg)
            if burst is not None and until is not None and dec is not None and dec.kind in ("feedback", "force") \
                    and dec.values["Counter"] == self.core.cycle % 16:
                until = min(until, time.monotonic() + burst)
        self.core.note_bus_state(getattr(self.bus, "state", can.BusState.ACTIVE) == can.BusState.ERROR)

    def flush_log(self) -> None:
        f = getattr(self.log, "file", None)
        if f is not None:
            try:
                f.flush()
            except (OSError, ValueError):
                pass

    # ------------------------------------------------------------------ BridgeCycle
    def begin(self, origin_ns: int, wait_s: float) -> None:
        self.core.origin_ns = int(origin_ns)
        self.core.supervisor.set_origin(self.core.origin_ns)
        self._sample_cycle(wait_s)

    def step(self, publish: bool, wait_s: float) -> None:
        self.send_commands()
        if publish:
            self._sample_cycle(wait_s)
        else:
            self.core.skip_cycle()

    def _sample_cycle(self, wait_s: float) -> None:
        self.drain(None)
        self.send(self.core.begin_cycle())
        self.sent_this_cycle = False
        self.drain(time.monotonic() + wait_s)
        js, wr = self.last_sample = self.core.sample()
        self.sink(js, wr)
        self.supervisor.note_published(self.core.stamp())

    def send_commands(self) -> None:
        """Cycle k's command frames (the supervisor's decision), once per cycle."""
        if self.sent_this_cycle or self.core.cycle < 0:
            return
        for f in self.core.command_frames():
            self.send(f)
        self.sent_this_cycle = True

    def offer_command(self, cmd: EffortCommand) -> str | None:
        return self.core.offer_command(cmd)

    def enable_refusal(self) -> str | None:
        return self.core.enable_refusal()

    def enabled(self, value: bool) -> None:
        if value:
            self.core.clear_latches()

    def commands_ready(self) -> None:
        self.send_commands()

    def torque_off(self) -> None:
        for f in self.core.off_frames():
            self.send(f)
        self.flush_log()

    def close(self) -> None:
        self.send_commands()
