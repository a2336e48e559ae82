"""Rolling-counter checking (4-bit counters of the module protocol)."""

from __future__ import annotations

from dataclasses import dataclass

from mrm_hw_bridge.protocol.dbc import COUNTER_MODULO

MAX_FORWARD_GAP = COUNTER_MODULO // 2
"""A forward jump of 2..8 means 1..7 lost frames; 9..15 (= −7..−1) means a stale frame."""


@dataclass
class CounterVerdict:
    """Outcome of one counter check.

    Attributes:
        accepted: False for a repeated or stale counter.
        reason: ``"first"``, ``"ok"``, ``"gap"``, ``"repeated"`` or ``"stale"``.
        lost: frames missing before this one (only for ``"gap"``).
    """

    accepted: bool
    reason: str
    lost: int = 0


class RollingCounter:
    """Tracks one sender's counter; the first frame (or one after :meth:`reset`) is always accepted."""

    def __init__(self, modulo: int = COUNTER_MODULO) -> None:
        self.modulo = modulo
        self.last: int | None = None

    def reset(self) -> None:
        """Forget the history (after the sender rebooted)."""
        self.last = None

    def check(self, counter: int) -> CounterVerdict:
        """Check ``counter`` and, if accepted, remember it."""
        if self.last is None:
            self.last = counter
            return CounterVerdict(True, "first")
        gap = (counter - self.last) % self.modulo
        if gap == 0:
            return CounterVerdict(False, "repeated")
        if gap > self.modulo // 2:
            return CounterVerdict(False, "stale")
        self.last = counter
        if gap == 1:
            return CounterVerdict(True, "ok")
        return CounterVerdict(True, "gap", gap - 1)
