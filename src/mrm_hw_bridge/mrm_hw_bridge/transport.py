"""Open any python-can bus from parameters (socketcan, pcan, kvaser, slcan, udp_multicast, remote, virtual,
mrm_emulator, mrm_loopback …).

``mrm_emulator`` (the emulated modules, ``mrm_sim.module_emulator.bus.EmulatorBus``) is a
python-can interface through mrm_sim's ``can.interface`` entry point: python-can finds it where
mrm_sim is installed (this package does not import the simulator). ``mrm_loopback`` is this
package's own (:mod:`mrm_hw_bridge.loopback_bus`).
"""

from __future__ import annotations

import errno
import time
from dataclasses import dataclass
from typing import Any

import can

from mrm_common.errors import ConfigError
from mrm_hw_bridge.loopback_bus import LoopbackUdpBus

TX_RETRIES = 3
"""Sends retried when the transmit queue is full, before the frame is dropped (counted)."""
TX_RETRY_WAIT_S = 0.0002
"""Wait between retries [s]: one classic 8-byte frame at 500 kbit/s takes ≈ 0.25 ms on the wire, so
each wait frees about one slot of the queue; 3 × 0.2 ms stays well inside a 1-2 ms control period."""


def tx_queue_full(exc: BaseException) -> bool:
    """True if a send failed only because the transmit queue is full (SocketCAN ``ENOBUFS``: the
    ``txqueuelen`` is exhausted while the controller is busy), which is no bus-off."""
    code = getattr(exc, "error_code", None)
    return code == errno.ENOBUFS or "No buffer space" in str(exc) or "Transmit buffer full" in str(exc)


@dataclass
class TxStats:
    """Transmit-queue counters of one bus (diagnostics ``tx_queue_full_retries`` / ``tx_queue_full_dropped``)."""

    retries: int = 0
    dropped: int = 0


def send_frame(bus: can.BusABC, msg: can.Message, stats: TxStats, retries: int = TX_RETRIES,
               wait_s: float = TX_RETRY_WAIT_S, sleep=time.sleep) -> bool:
    """Send ``msg``; a full transmit queue is retried ``retries`` times, then the frame is dropped
    and counted (False). Any other :class:`can.CanError` propagates (the caller treats it as bus-off)."""
    for attempt in range(retries + 1):
        try:
            bus.send(msg)
            return True
        except can.CanError as exc:
            if not tx_queue_full(exc):
                raise
            if attempt == retries:
                stats.dropped += 1
                return False
            stats.retries += 1
            sleep(wait_s)
    return False

def open_bus(interface: str, channel: str | None = None, bitrate: int | None = None, **kwargs: Any) -> can.BusABC:
    """A python-can bus; raises ConfigError naming the interface if it cannot be opened."""
    if interface == "mrm_loopback" and interface not in can.interfaces.BACKENDS:
        return LoopbackUdpBus(channel or "127.0.0.1:47500", **kwargs)
    args: dict[str, Any] = dict(kwargs)
    if channel:
        args["channel"] = channel
    if bitrate and interface not in ("udp_multicast", "virtual", "mrm_emulator", "mrm_loopback", "socketcan"):
        args["bitrate"] = bitrate
    try:  # interface "" (and no channel): python-can's own configuration (~/.canrc, can.ini, CAN_* variables)
        return can.Bus(interface=interface or None, **args)
    except (can.CanError, OSError, ValueError, ImportError, NotImplementedError) as exc:
        raise ConfigError("interface", f"cannot open python-can interface {interface!r} "
                                       f"(channel {channel!r}): {exc}") from exc
