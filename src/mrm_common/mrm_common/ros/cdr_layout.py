"""FixedLayout: read the doubles of a CDR message whose structure is known, without parsing it (ROS-free).

The graph's own per-cycle messages have a fixed structure for a given robot: the contract's joint
names, one trajectory point, an empty ``frame_id``. Only the stamp and the doubles change. A
:class:`FixedLayout` is made once from the encoder's own output with sentinel values; a message
then matches when it has the template's length and the template's bytes everywhere except the
stamp and the doubles, and its doubles are unpacked in one call per sequence. Anything else (other
names, another ``frame_id``, more points: a message from another publisher) does not match and
goes through the full decoder of :mod:`mrm_common.ros.wire`, which gives the specific reason.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence

_F64 = struct.Struct("<d")
_TIME = struct.Struct("<iI")
_NS = 1_000_000_000
STAMP_AT = 4
"""Byte offset of ``header.stamp`` (after the 4-byte CDR encapsulation)."""


class FixedLayout:
    """The doubles of messages built like ``encode(sentinels)``.

    Args:
        encode: builds the message (stamp 0) with the given doubles, in field order.
        count: how many doubles the message carries.
    """

    def __init__(self, encode: Callable[[Sequence[float]], bytes], count: int) -> None:
        # distinct, exactly representable values whose bytes cannot be mistaken for structure
        sentinels = [1234.5 + 0.25 * i for i in range(count)]
        template = encode(sentinels)
        offsets = []
        for s in sentinels:
            at = template.find(_F64.pack(s), STAMP_AT + 8)
            if at < 0 or template.find(_F64.pack(s), at + 1) >= 0:
                raise ValueError(f"sentinel {s} not found exactly once in the template")
            offsets.append(at)
        if offsets != sorted(offsets):
            raise ValueError("the doubles are not in field order in the template")
        runs: list[list[int]] = []  # [offset, count] of contiguous doubles (one CDR sequence each)
        for at in offsets:
            if runs and runs[-1][0] + 8 * runs[-1][1] == at:
                runs[-1][1] += 1
            else:
                runs.append([at, 1])
        fixed, pos = [(0, STAMP_AT)], STAMP_AT + 8
        for at, c in runs:
            fixed.append((pos, at))
            pos = at + 8 * c
        fixed.append((pos, len(template)))
        self.size = len(template)
        self._fixed = tuple((a, b, template[a:b]) for a, b in fixed if b > a)
        self._runs = tuple((at, struct.Struct(f"<{c}d")) for at, c in runs)

    def doubles(self, data: bytes) -> tuple[float, ...] | None:
        """The message's doubles in field order, or None when ``data`` is not built like the template."""
        if len(data) != self.size:
            return None
        for a, b, expected in self._fixed:
            if data[a:b] != expected:
                return None
        out: tuple[float, ...] = ()
        for at, unpack in self._runs:
            out += unpack.unpack_from(data, at)
        return out

    @staticmethod
    def stamp_ns(data: bytes) -> int:
        """``header.stamp`` [ns] of a message that matched."""
        sec, nsec = _TIME.unpack_from(data, STAMP_AT)
        return sec * _NS + nsec
