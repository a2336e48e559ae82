"""Encode/decode mrm module frames with cantools; reject and count malformed ones.

:class:`ModuleCodec` is used on both ends: the bridge encodes SYNC and commands
and decodes feedback, force, heartbeat and error frames; the emulator does the
reverse. Every received frame passes :meth:`ModuleCodec.decode`, which rejects

* error frames, remote frames and extended ids (``error_frame``, ``remote``, ``extended``),
* ids that belong to no configured node (``unknown_id``),
* a DLC other than the DBC's (``dlc``),
* a value outside its DBC minimum/maximum, e.g. an undefined state (``out_of_range``),
* a repeated or stale rolling counter (``repeated_counter``, ``stale_counter``),

and counts each reason in :attr:`ModuleCodec.rejected`; counter gaps are
counted in :attr:`ModuleCodec.lost`.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import can
from cantools.database.can import Database

from mrm_common.errors import ProtocolError
from mrm_hw_bridge.protocol import dbc
from mrm_hw_bridge.protocol.backend import BridgeProtocol
from mrm_hw_bridge.protocol.dbc import Mode
from mrm_hw_bridge.protocol.counters import RollingCounter

KIND_BY_TEMPLATE = {
    "Sync": "sync", "ModuleFeedback": "feedback", "ModuleCommand": "command",
    "ForceSensor": "force", "Heartbeat": "heartbeat", "ErrorReport": "error",
}
COUNTED_KINDS = ("feedback", "command", "force", "heartbeat", "error")
"""Kinds whose 4-bit rolling counter is checked per sender (SYNC has its own 16-bit counter)."""


@dataclass
class Decoded:
    """One accepted frame.

    Attributes:
        kind: ``sync``, ``feedback``, ``command``, ``force``, ``heartbeat`` or ``error``.
        node: node id (0 for SYNC).
        values: physical signal values (SI units, enumerations as ints).
        timestamp: the frame's timestamp [s].
        lost: frames of this stream missing before this one (counter gap).
    """

    kind: str
    node: int
    values: dict[str, float]
    timestamp: float = 0.0
    lost: int = 0


@dataclass
class CodecStats:
    """Frame counters of one codec (diagnostics)."""

    rx: Counter = field(default_factory=Counter)
    tx: Counter = field(default_factory=Counter)
    rejected: Counter = field(default_factory=Counter)
    lost: Counter = field(default_factory=Counter)

    def summary(self) -> dict[str, int]:
        """Flat totals: rx, tx, lost, malformed (all rejections) and one entry per reason."""
        out = {"rx_frames": sum(self.rx.values()), "tx_frames": sum(self.tx.values()),
               "lost_frames": sum(self.lost.values()), "malformed_frames": sum(self.rejected.values())}
        out.update({f"rejected_{k}": v for k, v in sorted(self.rejected.items())})
        return out


def frame_rejection(msg: can.Message) -> str | None:
    """Why no module protocol (mrm or CiA 402, either end) takes ``msg``: ``error_frame``, ``remote``,
    ``extended`` (29-bit id), or None. The one check every decoder makes first."""
    if msg.is_error_frame:
        return "error_frame"
    if msg.is_remote_frame:
        return "remote"
    if msg.is_extended_id:
        return "extended"
    return None


class ModuleCodec(BridgeProtocol):
    """The ``mrm`` protocol for one bus configuration (both ends; the bridge backend of ``mrm``).

    Args:
        module_ids: CAN node ids of the joint modules, joint order (``joint_1`` first).
        force_id: node id of the handle force sensor, or None if there is none.
        db: the module database (default: the shipped DBC).
        accept: kinds this end receives (default: all); others are ``unknown_id``.
    """

    def __init__(self, module_ids: list[int], force_id: int | None = None, db: Database | None = None,
                 accept: tuple[str, ...] | None = None) -> None:
        dbc.check_node_ids(list(module_ids), force_id)
        self.db = db or dbc.load_database()
        self.module_ids = [int(i) for i in module_ids]
        self.force_id = force_id
        self.templates = {KIND_BY_TEMPLATE[m.name]: m for m in self.db.messages}
        self._ranges = {kind: [(sig.name, -math.inf if sig.minimum is None else sig.minimum,
                                math.inf if sig.maximum is None else sig.maximum) for sig in m.signals]
                        for kind, m in self.templates.items()}
        """Per kind: (signal, minimum, maximum) as the DBC states them (checked before encoding)."""
        self._by_id: dict[int, tuple[str, int]] = {dbc.SYNC_ID: ("sync", 0)}
        for node in self.module_ids:
            for kind in ("feedback", "command", "heartbeat", "error"):
                self._by_id[self.templates[kind].frame_id + node] = (kind, node)
        if force_id is not None:
            for kind in ("force", "heartbeat", "error"):
                self._by_id[self.templates[kind].frame_id + force_id] = (kind, force_id)
        self.accept = set(accept) if accept else set(KIND_BY_TEMPLATE.values())
        self._counters: dict[tuple[str, int], RollingCounter] = {}
        self.stats = CodecStats()

    name = "mrm"

    # ------------------------------------------------------------------ encoding
    def frame_id(self, kind: str, node: int = 0) -> int:
        """Bus id of a frame kind for a node."""
        return dbc.SYNC_ID if kind == "sync" else self.templates[kind].frame_id + node

    def encode(self, kind: str, node: int, values: dict[str, float], timestamp: float = 0.0) -> can.Message:
        """Encode one frame; raises ProtocolError for a missing, non-finite or out-of-range value."""
        msg = self.templates[kind]
        for sig, lo, hi in self._ranges[kind]:
            v = values.get(sig)
            if v is None or not math.isfinite(float(v)):
                raise ProtocolError(f"{msg.name}.{sig} = {v!r}: missing or not finite")
            if v < lo or v > hi:
                raise ProtocolError(f"{msg.name} for node {node}: {sig} = {v!r} is outside [{lo}, {hi}]")
        try:  # the checks above are cantools' strict ones (every signal present, finite, in range), done once
            data = msg.encode(values, strict=False)
        except Exception as exc:  # cantools raises EncodeError / ValueError variants
            raise ProtocolError(f"{msg.name} for node {node}: {exc}") from exc
        self.stats.tx[kind] += 1
        return can.Message(arbitration_id=self.frame_id(kind, node), data=data, is_extended_id=False,
                           timestamp=timestamp)

    def sync(self, cycle: int, timestamp: float = 0.0) -> can.Message:
        """SYNC that starts cycle ``cycle`` (sent as cycle mod 65536)."""
        return self.encode("sync", 0, {"SyncCounter": cycle % dbc.SYNC_MODULO}, timestamp)

    def command(self, node: int, torque: float, enable: bool, mode: int, counter: int, cycle: int,
                timestamp: float = 0.0) -> can.Message:
        """Torque command for ``node`` for cycle ``cycle`` [N·m at the output]."""
        return self.encode("command", node, {
            "TorqueSetpoint": torque, "Enable": int(bool(enable)), "Mode": int(mode),
            "Counter": counter % dbc.COUNTER_MODULO, "CycleEcho": cycle % dbc.CYCLE_ECHO_MODULO}, timestamp)

    def applied_torque(self, node: int, msg: can.Message) -> float | None:
        """``TorqueSetpoint`` as the module decodes it (0.001 N·m quantum) when the frame enables torque mode, else 0."""
        v = self.templates["command"].decode(bytes(msg.data), scaling=True, decode_choices=False)
        if not isinstance(v, dict):  # a multiplexed container: none in the mrm DBC
            return None
        torque, enable, mode = v["TorqueSetpoint"], v["Enable"], v["Mode"]
        if not all(isinstance(x, (int, float)) for x in (torque, enable, mode)):
            return None
        return float(torque) if enable and int(mode) == Mode.TORQUE else 0.0  # type: ignore[arg-type]

    # ------------------------------------------------------------------ decoding
    def _reject(self, reason: str) -> None:
        self.stats.rejected[reason] += 1

    def reset_stream(self, kind: str, node: int) -> None:
        """Forget a sender's counter history (after it rebooted)."""
        self._counters.pop((kind, node), None)

    def reset_node(self, node: int) -> None:
        """Forget every counter history of ``node``."""
        for kind in COUNTED_KINDS:
            self.reset_stream(kind, node)

    def decode(self, msg: can.Message, now_s: float | None = None) -> Decoded | None:
        """Decode a received frame, or count why it was rejected and return None."""
        unusable = frame_rejection(msg)
        if unusable is not None:
            self._reject(unusable)
            return None
        hit = self._by_id.get(msg.arbitration_id)
        if hit is None or hit[0] not in self.accept:
            self._reject("unknown_id")
            return None
        kind, node = hit
        tmpl = self.templates[kind]
        if msg.dlc != tmpl.length or len(msg.data) != tmpl.length:
            self._reject("dlc")
            return None
        decoded = tmpl.decode(bytes(msg.data), decode_choices=False, scaling=True)
        if not isinstance(decoded, dict):  # a multiplexed container: none in the mrm DBC
            self._reject("unknown_id")
            return None
        values: dict[str, float] = {}
        for sig in tmpl.signals:
            v = decoded[sig.name]
            if not isinstance(v, (int, float)) or (sig.minimum is not None and v < sig.minimum - 1e-9) \
                    or (sig.maximum is not None and v > sig.maximum + 1e-9):
                self._reject("out_of_range")
                return None
            values[sig.name] = v
        lost = 0
        if kind in COUNTED_KINDS:
            verdict = self._counters.setdefault((kind, node), RollingCounter()).check(int(values["Counter"]))
            if not verdict.accepted:
                self._reject(f"{verdict.reason}_counter")
                return None
            lost = verdict.lost
            if lost:
                self.stats.lost[kind] += lost
        self.stats.rx[kind] += 1
        return Decoded(kind, node, values, float(msg.timestamp or 0.0), lost)
