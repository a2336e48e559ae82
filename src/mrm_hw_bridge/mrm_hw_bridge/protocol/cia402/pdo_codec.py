"""Pack / unpack one PDO with a precompiled ``struct`` built from canopen's ``PdoMap``.

canopen builds the map (from the EDS, or read back by SDO) and packs values through
``PdoVariable.raw`` — an object-dictionary lookup, a type dispatch and a bytearray splice per
variable, per frame. At 1 kHz with several modules that is a large part of a period in Python, so
the cycle uses a ``struct.Struct`` compiled once from the same map (offsets, lengths, signedness
from the dictionary's data types). Maps with variables that are not whole bytes keep canopen's path.
"""

from __future__ import annotations

import struct

from canopen.objectdictionary.datatypes import SIGNED_TYPES

_CODES = {8: "b", 16: "h", 32: "i", 64: "q"}


class PdoCodec:
    """``pack({index: value}) -> bytes`` and ``unpack(data) -> {index: value}`` for one ``PdoMap``."""

    def __init__(self, pdo) -> None:
        self.pdo = pdo
        self.cob_id = int(pdo.cob_id)
        self.length = pdo.length // 8
        self.indices = [int(v.index) for v in pdo.map]
        fmt, offset, ok = "<", 0, pdo.length % 8 == 0
        for v in pdo.map:
            if v.offset != offset or v.length not in _CODES:
                ok = False
                break
            code = _CODES[v.length]
            fmt += code if v.od.data_type in SIGNED_TYPES else code.upper()
            offset += v.length
        self._struct = struct.Struct(fmt) if ok else None

    def pack(self, values: dict[int, int]) -> bytes:
        if self._struct is not None:
            return self._struct.pack(*(int(values[i]) for i in self.indices))
        for v in self.pdo.map:
            v.raw = int(values[v.index])
        return bytes(self.pdo.data)

    def unpack(self, data: bytes) -> dict[int, int]:
        if self._struct is not None:
            return dict(zip(self.indices, self._struct.unpack(data)))
        self.pdo.data = bytearray(data)
        return {int(v.index): int(v.raw) for v in self.pdo.map}
