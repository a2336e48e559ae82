"""Fixed-layout CDR messages by template: the bytes of the real encoder, at a fraction of its cost.

A message whose shape does not change from cycle to cycle (the same joint names, frame id and
array lengths: ``joint_states``, ``wrench``, ``effort_command``, ``critic`` …) differs between
cycles only in its stamp and its float64 values, at fixed byte offsets. :class:`CdrTemplate`
encodes the message once with the real encoder (:mod:`mrm_common.messages`) and unique sentinel
values, finds where the stamp and each value landed, and from then on writes a new message by
copying the template and packing the stamp and the values in place (a few µs instead of tens).
The result is byte-identical to the real encoder (tests/bag/test_cdr_template.py checks that
for every template it builds with random values); a shape the template cannot locate (a
sentinel not found exactly once) raises ProtocolError at construction, never a wrong message.

Used by the in-process recorder (``mrm sim``), which encodes ≈ 13 messages per cycle.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence

from mrm_common.errors import ProtocolError

NS_PER_S = 1_000_000_000
_TIME = struct.Struct("<iI")
_SENTINEL_SEC, _SENTINEL_NSEC = 0x3C5A3C5A, 0x1D2B3C4D  # nsec < 1e9
_SENTINEL_STAMP = _SENTINEL_SEC * NS_PER_S + _SENTINEL_NSEC


def _sentinel(i: int) -> float:
    """A finite float64 with an 8-byte pattern that occurs nowhere else in a message."""
    return struct.unpack("<d", struct.pack("<Q", 0x5A96_3C00_0000_0000 + 0x0001_0000_0101 * (i + 1)))[0]


class CdrTemplate:
    """A fixed-layout message: ``encode(stamp_ns, values)`` gives the real encoder's bytes.

    Args:
        build: ``build(stamp_ns, values)`` → CDR bytes with the real encoder; ``values`` is a list
            of ``n_values`` floats placed into the message (each exactly once).
        n_values: how many float64 values vary per message.
        stamped: the message carries the stamp (a header or a Time); False for e.g. Float64MultiArray.
    """

    def __init__(self, build: Callable[[int, list[float]], bytes], n_values: int, stamped: bool = True) -> None:
        self.n_values = int(n_values)
        values = [_sentinel(i) for i in range(self.n_values)]
        raw = build(_SENTINEL_STAMP, values)
        self.template = bytes(raw)
        self._stamp_at = self._find(_TIME.pack(_SENTINEL_SEC, _SENTINEL_NSEC), "stamp") if stamped else None
        offsets = [self._find(struct.pack("<d", v), f"value {i}") for i, v in enumerate(values)]
        # contiguous runs of values: one pack_into each
        self._runs: list[tuple[int, int, int, struct.Struct]] = []  # (offset, first value, count, packer)
        i = 0
        while i < len(offsets):
            j = i + 1
            while j < len(offsets) and offsets[j] == offsets[j - 1] + 8:
                j += 1
            self._runs.append((offsets[i], i, j - i, struct.Struct(f"<{j - i}d")))
            i = j
        self._one_run = self._runs[0] if len(self._runs) == 1 else None

    def _find(self, pattern: bytes, what: str) -> int:
        at = self.template.find(pattern)
        if at < 0 or self.template.find(pattern, at + 1) >= 0:
            raise ProtocolError(f"CDR template: the {what} is not found exactly once in the message")
        return at

    def encode(self, stamp_ns: int, values: Sequence[float] = ()) -> bytes:
        """The message of ``stamp_ns`` [ns] (>= 0) with ``values`` (``n_values`` floats)."""
        buf = bytearray(self.template)
        if self._stamp_at is not None:
            sec, nsec = divmod(stamp_ns, NS_PER_S)
            _TIME.pack_into(buf, self._stamp_at, sec, nsec)
        if self._one_run is not None:
            off, _, _, packer = self._one_run
            packer.pack_into(buf, off, *values)
        else:
            for off, first, count, packer in self._runs:
                packer.pack_into(buf, off, *values[first:first + count])
        return bytes(buf)
