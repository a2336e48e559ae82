"""A CAN bus over UDP datagrams on 127.0.0.1 only (``interface="mrm_loopback"``): the CAN bench transport.

SocketCAN/vcan needs AF_CAN and python-can's ``udp_multicast`` needs msgpack; this
bus needs neither and cannot leave the host: every participant binds
``127.0.0.1:port_base + index`` and sends each frame to the other ``size − 1``
ports (a broadcast medium, like CAN). One datagram = one classic frame:
``<d I B B 8s`` (timestamp [s], id, flags, DLC, data). Flags: bit 0 extended id,
bit 1 remote, bit 2 error frame.

Args (``can.Bus(interface="mrm_loopback", channel="127.0.0.1:47500", index=0, size=2)``):
    channel: ``"127.0.0.1:<port_base>"`` (the host part must be a loopback address).
    index: this participant's slot, 0 .. size−1.
    size: number of participants.
"""

from __future__ import annotations

import ipaddress
import select
import socket
import struct
import time
from typing import Any

import can

from mrm_common.errors import ConfigError

_FMT = struct.Struct("<dIBB8s")


def _parse_channel(channel: Any) -> tuple[str, int]:
    text = str(channel or "127.0.0.1:47500")
    host, _, port = text.rpartition(":")
    host = host or "127.0.0.1"
    try:
        if not ipaddress.ip_address(host).is_loopback:
            raise ConfigError("channel", f"mrm_loopback only binds loopback addresses, got {host!r}")
        return host, int(port)
    except ValueError as exc:
        raise ConfigError("channel", f"expected '127.0.0.1:<port>', got {text!r}") from exc


class LoopbackUdpBus(can.BusABC):
    """Broadcast CAN over loopback UDP (see module docstring)."""

    def __init__(self, channel: Any = "127.0.0.1:47500", index: int = 0, size: int = 2,
                 receive_own_messages: bool = False, **kwargs: Any) -> None:
        super().__init__(channel, **kwargs)
        host, base = _parse_channel(channel)
        index, size = int(index), int(size)
        if not (2 <= size <= 16 and 0 <= index < size and 1024 <= base <= 65535 - size):
            raise ConfigError("index", f"need 0 <= index < size <= 16 and a port base in 1024..{65535 - size}")
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        try:
            self._sock.bind((host, base + index))
        except OSError as exc:
            self._sock.close()
            raise ConfigError("channel", f"cannot bind {host}:{base + index}: {exc}") from exc
        self._peers = [(host, base + i) for i in range(size) if i != index]
        self.receive_own_messages = receive_own_messages
        self._own: list[can.Message] = []
        self.channel_info = f"mrm_loopback {host}:{base} slot {index}/{size}"
        self._channel = f"lo{index}"

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        flags = int(msg.is_extended_id) | (int(msg.is_remote_frame) << 1) | (int(msg.is_error_frame) << 2)
        ts = time.time()
        pkt = _FMT.pack(ts, msg.arbitration_id, flags, msg.dlc, bytes(msg.data).ljust(8, b"\0"))
        for peer in self._peers:
            try:
                self._sock.sendto(pkt, peer)
            except ConnectionRefusedError:
                pass  # nobody listens on that slot (yet): like an unacknowledged frame
            except OSError as exc:
                raise can.CanOperationError(f"mrm_loopback send failed: {exc}") from exc
        if self.receive_own_messages:
            self._own.append(can.Message(timestamp=ts, arbitration_id=msg.arbitration_id, data=bytes(msg.data),
                                         dlc=msg.dlc, is_extended_id=msg.is_extended_id, is_rx=False,
                                         channel=self._channel))

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if self._own:
            return self._own.pop(0), False
        try:
            ready, _, _ = select.select([self._sock], [], [], timeout)
        except (OSError, ValueError):
            return None, False
        if not ready:
            return None, False
        try:
            pkt = self._sock.recv(64)
        except OSError:  # ICMP port unreachable from an earlier send
            return None, False
        if len(pkt) != _FMT.size:
            return None, False
        ts, arb, flags, dlc, data = _FMT.unpack(pkt)
        dlc = min(dlc, 8)
        msg = can.Message(timestamp=ts, arbitration_id=arb, is_extended_id=bool(flags & 1),
                          is_remote_frame=bool(flags & 2), is_error_frame=bool(flags & 4), dlc=dlc,
                          data=data[:dlc], is_rx=True, channel=self._channel)
        return msg, False

    def shutdown(self) -> None:
        self._sock.close()
        super().shutdown()
