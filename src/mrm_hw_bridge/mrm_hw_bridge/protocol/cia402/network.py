"""A canopen ``Network`` without threads, for a deterministic lockstep over any python-can bus.

canopen's own ``Network.connect`` starts a python-can ``Notifier`` (a reader thread that
calls ``notify`` for every frame) and sends PDOs, heartbeats and SYNC from
``PeriodicMessageTask`` threads. That is right for a real-time master, but a lockstep bench
must decide every frame's order from one thread: the emulated modules answer SYNC k with
frames that must be handled before cycle k's commands, and the in-process emulator bus
(``mrm_emulator``) is not thread-safe. So this network, following canopen's documented
custom-backend hooks (override ``send_message``, call ``notify``):

* sends every frame through a callable (the bridge's bus, or the emulator's outbox),
* gets received frames from its owner through ``notify`` (same thread, in bus order),
* runs an SDO request/response on the calling thread: after sending a request it reads the
  bus itself (``recv`` with a timeout) until the server's answer is there, notifying every
  frame it reads (``pump``), so canopen's blocking SDO client works without a reader thread,
* refuses periodic tasks (the cycle sends SYNC and PDOs itself; heartbeats are the
  emulator's timer).
"""

from __future__ import annotations

import time
from typing import Callable

import can
import canopen

SDO_RX_BASE, SDO_TX_BASE = 0x600, 0x580
"""SDO request (client → server) and response (server → client) COB-ID bases (CiA 301 predefined set)."""


class _NoTask:
    """Stands in for canopen's periodic task: nothing is sent from a thread."""

    def stop(self) -> None:
        pass

    def update(self, data: bytes) -> None:
        pass


class LockstepNetwork(canopen.Network):
    """canopen network driven from the owner's thread (see module docstring).

    Args:
        send: delivers one frame (raises ``can.CanError`` like a bus).
        recv: ``recv(timeout)`` of the bus for SDO answers (None: answers come through ``notify``).
        sdo_timeout_s: longest wait for one SDO answer [s].
        on_frame: called for every frame the SDO pump reads that is no SDO answer (so the owner
            sees heartbeats, EMCYs ... received meanwhile).
    """

    def __init__(self, send: Callable[[can.Message], None],
                 recv: Callable[[float], can.Message | None] | None = None, sdo_timeout_s: float = 0.5,
                 on_frame: Callable[[can.Message], None] | None = None) -> None:
        super().__init__(bus=None)
        self._send = send
        self._recv = recv
        self.sdo_timeout_s = float(sdo_timeout_s)
        self.on_frame = on_frame
        self.clock: Callable[[], float] = lambda: 0.0
        """Time stamps handed to canopen for received frames [s] (the owner's clock)."""

    def send_message(self, can_id: int, data: bytes, remote: bool = False) -> None:
        msg = can.Message(arbitration_id=can_id, data=bytes(data), is_extended_id=can_id > 0x7FF,
                          is_remote_frame=remote, timestamp=self.clock())
        self._send(msg)
        if self._recv is not None and SDO_RX_BASE < can_id <= SDO_RX_BASE + 0x7F:
            self.pump(SDO_TX_BASE + (can_id - SDO_RX_BASE))

    def pump(self, until_id: int, timeout_s: float | None = None) -> bool:
        """Read the bus until a frame with ``until_id`` arrived (True) or ``timeout_s`` (default
        ``sdo_timeout_s``) passed."""
        deadline = time.monotonic() + (self.sdo_timeout_s if timeout_s is None else timeout_s)
        if self._recv is None:  # sending only (no bus to read): nothing can arrive
            return False
        while True:
            left = deadline - time.monotonic()
            msg = self._recv(max(0.0, min(0.05, left)))
            if msg is not None and not msg.is_error_frame:
                self.notify(msg.arbitration_id, bytearray(msg.data), self.clock())
                if msg.arbitration_id == until_id:
                    return True
                if self.on_frame is not None:
                    self.on_frame(msg)
            elif left <= 0:
                return False

    # canopen annotates the concrete threaded PeriodicMessageTask; callers only use stop()/update(), as _NoTask has
    def send_periodic(  # type: ignore[override]
            self, can_id: int, data: bytes, period: float, remote: bool = False) -> _NoTask:
        return _NoTask()

    def check(self) -> None:
        pass
