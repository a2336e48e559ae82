"""The module-protocol seam: one ABC per end of the bus, named backends (``mrm``, ``cia402``).

Like python-can's ``BusABC`` interfaces, the bridge core (``CanBridgeCore``) and the
emulator (``ModuleEmulator``) talk to a backend through these contracts only, so neither
knows which frames are on the wire:

* :class:`BridgeProtocol` (the bridge's end): SYNC, one command frame per module, decoding
  of feedback / force / heartbeat / error frames into protocol-neutral :class:`Decoded`
  values (SI units, ``ModuleState``), a start-up over the bus (CANopen: NMT + SDO) and a
  watchdog hook (CANopen: heartbeat consumer).
* :class:`EmulatedProtocol` (the modules' end): decoding of SYNC and commands into the
  emulated firmware's command values, encoding of feedback, force, heartbeat and error frames,
  and protocol services the firmware answers by itself (CANopen: SDO server, NMT slave).

:func:`mrm_hw_bridge.protocol.bus_description.bridge_protocol` and ``emulated_protocol`` build a backend by name.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, Protocol, Sequence

import can

from mrm_common.errors import ConfigError
from mrm_hw_bridge.protocol.dbc import ErrorCode, Mode, ModuleState

if TYPE_CHECKING:
    from mrm_hw_bridge.protocol.codec import CodecStats, Decoded  # codec.py implements these ABCs

PROTOCOL_NAMES = ("mrm", "cia402")


class FrameIO(Protocol):
    """What a start-up (and ``mrm_hw_bridge.loop.CanLoop``) needs of a bus: python-can's ``send`` and ``recv``."""

    def send(self, msg: can.Message, timeout: float | None = None) -> None: ...

    def recv(self, timeout: float | None = None) -> can.Message | None: ...


class BridgeProtocol(ABC):
    """The bridge's end of a module protocol (see module docstring)."""

    name: str = ""
    stats: "CodecStats"

    @abstractmethod
    def sync(self, cycle: int, timestamp: float = 0.0) -> can.Message:
        """The SYNC frame that starts cycle ``cycle``."""

    @abstractmethod
    def command(self, node: int, torque: float, enable: bool, mode: int, counter: int, cycle: int,
                timestamp: float = 0.0) -> can.Message:
        """One module's command for cycle ``cycle``: ``torque`` [N·m at the output], ``mode`` a ``Mode``.

        Raises:
            ProtocolError: a non-finite torque (the supervisor has already limited it).
        """

    def stop_command(self, node: int, counter: int, cycle: int, timestamp: float = 0.0) -> can.Message:
        """Torque off now (estop, shutdown): default the OFF command."""
        return self.command(node, 0.0, False, Mode.OFF, counter, cycle, timestamp)

    def applied_torque(self, node: int, msg: can.Message) -> float | None:
        """The output torque [N·m] module ``node`` applies for its command frame ``msg`` as the wire carries it
        (the protocol's quantum; 0 unless the frame enables torque mode), the module's own clip to its rated
        torque aside; None if this end cannot tell (default)."""
        return None

    @abstractmethod
    def decode(self, msg: can.Message, now_s: float | None = None) -> "Decoded | None":
        """A received frame as protocol-neutral values, or None (rejected and counted, or protocol-internal).

        Feedback: ``Position`` [rad], ``Velocity`` [rad/s], ``JointTorque`` τ_s [N·m], ``State``
        (a ``ModuleState``), ``Counter`` (cycle mod 16 it answers). Error: ``ErrorCode``, ``State``;
        ``SafeStop`` = 1 asks the bridge for the safe state (e.g. a CANopen EMCY).
        """

    def reset_node(self, node: int) -> None:
        """Forget what is known of a node's streams (it rebooted)."""

    def start(self, io: FrameIO) -> None:
        """Bring the modules up over ``io`` before the first cycle (default: nothing to do)."""

    def restart(self, nodes: Sequence[int]) -> None:
        """Bring rebooted nodes up again (called at an explicit enable; default: nothing to do)."""

    def watch(self, now_s: float) -> list[tuple[int, str]]:
        """(node, reason) for every module whose life sign just went missing (default: none)."""
        return []

    def describe(self) -> dict[str, str]:
        """Protocol-specific diagnostics values (default: none)."""
        return {}


class EmulatedProtocol(ABC):
    """The modules' end of a module protocol (see module docstring)."""

    name: str = ""
    sync_modulo: int
    """The SYNC counter wraps at this value (cycle k is recovered from its gap)."""
    stats: "CodecStats"

    @abstractmethod
    def decode(self, msg: can.Message, now_s: float) -> "Decoded | None":
        """``sync`` (``SyncCounter``) or ``command`` (``TorqueSetpoint`` [N·m], ``Enable``, ``Mode``,
        ``CycleEcho``) for one module; None for a rejected or protocol-internal frame (answers: :meth:`replies`)."""

    @abstractmethod
    def feedback(self, node: int, position: float, velocity: float, torque: float, applied: float,
                 state: "ModuleState", cycle: int, timestamp: float) -> list[can.Message]:
        """One module's answer to SYNC ``cycle`` (q [rad], q̇ [rad/s], τ_s [N·m], applied torque [N·m])."""

    @abstractmethod
    def heartbeat(self, node: int, state: "ModuleState", timestamp: float) -> can.Message:
        """A module's heartbeat."""

    @abstractmethod
    def error(self, node: int, code: "ErrorCode", state: "ModuleState", timestamp: float) -> list[can.Message]:
        """Frames reporting an error event (``ErrorCode.NONE``: the error was cleared)."""

    @abstractmethod
    def cyclic_ids(self) -> set[int]:
        """Ids of the frames answered to every SYNC (the ones fault injection corrupts)."""

    def corrupt_state(self, arbitration_id: int, data: bytearray) -> bytearray:
        """``data`` of a cyclic frame with an invalid state field (default: the mrm layout's last nibble)."""
        data[-1] = (data[-1] & 0xF0) | 0x0F
        return data

    def bind(self, firmware: Any) -> None:
        """The emulator whose modules speak this protocol (default: not needed)."""

    def reboot(self, node: int, timestamp: float) -> None:
        """The module power-cycled: forget its protocol state."""

    def replies(self) -> list[can.Message]:
        """Frames the protocol services answered since the last call (default: none)."""
        return []

    def accepts_commands(self, node: int) -> bool:
        """False while the module must ignore commands (CANopen: not NMT operational)."""
        return True


def check_name(name: str, key: str = "protocol") -> str:
    """``name`` if it is a known backend, else ConfigError naming the choices."""
    if name not in PROTOCOL_NAMES:
        raise ConfigError(key, f"unknown module protocol {name!r} (known: {', '.join(PROTOCOL_NAMES)})")
    return name
