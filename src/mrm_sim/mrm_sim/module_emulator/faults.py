"""Fault injection of the module emulator (all off by default).

Every probability is per frame and drawn from one seeded generator, so a run
with the same seed injects the same faults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import can
import numpy as np

from mrm_common.errors import ParameterError
from mrm_hw_bridge.protocol.dbc import ErrorCode


@dataclass
class FaultConfig:
    """What to break, and when.

    Attributes:
        drop_rate: fraction of frames lost, each direction (to and from the modules), 0..1.
        delay_s: extra latency of every frame the emulator sends [s], >= 0.
        corrupt_rate: fraction of sent frames corrupted (short DLC, invalid state, repeated counter), 0..1.
        unknown_rate: probability per cycle of an extra frame with an id no node owns, 0..1.
        reset_at_cycle: ``{node_id: cycle}``: that module reboots when SYNC ``cycle`` arrives.
        bus_off_at_cycle: cycle at which the bus goes bus-off (None = never).
        bus_off_s: how long the bus stays off [s].
        fault_at_cycle: ``{node_id: cycle}``: that module enters FAULT (error report / CANopen EMCY) at SYNC ``cycle``.
        fault_code: the ``ErrorCode`` of that fault (default OVER_TEMPERATURE, 0x4002).
        heartbeat_loss_at_cycle: ``{node_id: cycle}``: that module sends no heartbeat from SYNC ``cycle`` on.
        seed: seed of the fault generator.
    """

    drop_rate: float = 0.0
    delay_s: float = 0.0
    corrupt_rate: float = 0.0
    unknown_rate: float = 0.0
    reset_at_cycle: dict[int, int] = field(default_factory=dict)
    bus_off_at_cycle: int | None = None
    bus_off_s: float = 0.05
    fault_at_cycle: dict[int, int] = field(default_factory=dict)
    fault_code: int = 0x4002
    heartbeat_loss_at_cycle: dict[int, int] = field(default_factory=dict)
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("drop_rate", "corrupt_rate", "unknown_rate"):
            v = float(getattr(self, name))
            if not 0.0 <= v <= 1.0:
                raise ParameterError(f"faults.{name}", f"must be in [0, 1], got {v}")
        for name in ("delay_s", "bus_off_s"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and 0.0 <= v <= 10.0):
                raise ParameterError(f"faults.{name}", f"must be in [0, 10] s, got {v}")
        self.reset_at_cycle = {int(k): int(v) for k, v in dict(self.reset_at_cycle).items()}
        self.fault_at_cycle = {int(k): int(v) for k, v in dict(self.fault_at_cycle).items()}
        self.heartbeat_loss_at_cycle = {int(k): int(v) for k, v in dict(self.heartbeat_loss_at_cycle).items()}
        if int(self.fault_code) not in ErrorCode._value2member_map_ or int(self.fault_code) == 0:
            raise ParameterError("faults.fault_code", f"must be an ErrorCode other than NONE, got {self.fault_code!r}")

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> "FaultConfig":
        """Build from a parameter mapping; unknown keys are errors naming the key."""
        data = dict(data or {})
        known = {f.name for f in fields(cls)}
        bad = sorted(set(data) - known)
        if bad:
            raise ParameterError(f"faults.{bad[0]}", f"unknown fault parameter (known: {', '.join(sorted(known))})")
        return cls(**data)


class FaultInjector:
    """Applies a :class:`FaultConfig` to frames."""

    def __init__(self, config: FaultConfig) -> None:
        self.config = config
        self.rng = np.random.default_rng(config.seed)
        self.dropped_in = 0
        self.dropped_out = 0
        self.corrupted = 0
        self.unknown_sent = 0

    def drop_incoming(self) -> bool:
        """True if a frame sent to the modules is lost."""
        if self.config.drop_rate and self.rng.random() < self.config.drop_rate:
            self.dropped_in += 1
            return True
        return False

    def drop_outgoing(self) -> bool:
        """True if a frame sent by the modules is lost."""
        if self.config.drop_rate and self.rng.random() < self.config.drop_rate:
            self.dropped_out += 1
            return True
        return False

    def maybe_corrupt(self, msg: can.Message, previous: can.Message | None, corrupt_state=None) -> can.Message:
        """Return a cyclic frame ``msg`` or a corrupted copy (short DLC, invalid state field, or a repeat of
        ``previous``); ``corrupt_state(data)`` writes the protocol's invalid state (default: mrm's last nibble)."""
        if not self.config.corrupt_rate or self.rng.random() >= self.config.corrupt_rate:
            return msg
        self.corrupted += 1
        how = int(self.rng.integers(3))
        data = bytearray(msg.data)
        if how == 0 and len(data) > 1:
            data = data[:-1]
        elif how == 1 or previous is None:
            if corrupt_state is not None:
                data = corrupt_state(msg.arbitration_id, data)
            else:
                data[-1] = (data[-1] & 0xF0) | 0x0F  # feedback/force: low nibble of the last byte = State → 15, undefined
        else:
            return can.Message(arbitration_id=previous.arbitration_id, data=bytes(previous.data),
                               is_extended_id=False, timestamp=msg.timestamp)
        return can.Message(arbitration_id=msg.arbitration_id, data=bytes(data), is_extended_id=False,
                           timestamp=msg.timestamp)

    def unknown_frame(self, timestamp: float) -> can.Message | None:
        """Maybe an extra frame with an id no mrm node uses (0x600 range: unassigned here)."""
        if not self.config.unknown_rate or self.rng.random() >= self.config.unknown_rate:
            return None
        self.unknown_sent += 1
        return can.Message(arbitration_id=0x600 + int(self.rng.integers(1, 128)),
                           data=bytes(self.rng.integers(0, 256, 8, dtype=np.uint8)), is_extended_id=False,
                           timestamp=timestamp)
