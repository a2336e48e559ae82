"""Open any python-can bus from parameters (socketcan, pcan, kvaser, slcan, udp_multicast, remote, virtual,
mrm_emulator, mrm_loopback …).

``mrm_emulator`` is registered as a python-can interface through the ``can.interface``
entry point group; if the environment was installed before that entry point existed,
:func:`open_bus` instantiates :class:`~mrm_hw_bridge.emulator.bus.EmulatorBus` directly.
"""

from __future__ import annotations

from typing import Any

import can

from mrm_common.errors import ConfigError

def open_bus(interface: str, channel: str | None = None, bitrate: int | None = None, **kwargs: Any) -> can.BusABC:
    """A python-can bus; raises ConfigError naming the interface if it cannot be opened."""
    if interface == "mrm_emulator" and interface not in can.interfaces.BACKENDS:
        from mrm_hw_bridge.emulator.bus import EmulatorBus

        return EmulatorBus(channel or "mrm0", **kwargs)
    if interface == "mrm_loopback" and interface not in can.interfaces.BACKENDS:
        from mrm_hw_bridge.loopback_bus import LoopbackUdpBus

        return LoopbackUdpBus(channel or "127.0.0.1:47500", **kwargs)
    args: dict[str, Any] = dict(kwargs)
    if channel:
        args["channel"] = channel
    if bitrate and interface not in ("udp_multicast", "virtual", "mrm_emulator", "mrm_loopback", "socketcan"):
        args["bitrate"] = bitrate
    try:
        return can.Bus(interface=interface, **args)
    except (can.CanError, OSError, ValueError, ImportError, NotImplementedError) as exc:
        raise ConfigError("interface", f"cannot open python-can interface {interface!r} "
                                       f"(channel {channel!r}): {exc}") from exc
