"""Exact bit counts of classic CAN frames (with bit stuffing) and bus-load theory.

A classic frame is SOF, arbitration, control, data and CRC-15 (the part that is
bit-stuffed: after five equal bits the transmitter inserts one of the opposite
level, and stuff bits count towards the next run), then CRC delimiter, ACK
slot, ACK delimiter, 7 bit EOF and 3 bit intermission (never stuffed).
"""

from __future__ import annotations

import re
from functools import lru_cache

import can

UNSTUFFED_TAIL_BITS = 1 + 1 + 1 + 7 + 3
"""CRC delimiter, ACK slot, ACK delimiter, end of frame, intermission."""


CRC15_POLY = 0x4599


def _make_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 7
        for _ in range(8):
            crc = ((crc << 1) ^ CRC15_POLY) if crc & 0x4000 else crc << 1
            crc &= 0x7FFF
        table.append(crc)
    return table


_CRC_TABLE = _make_table()
_RUNS = re.compile(r"0+|1+")


def crc15(bits: str) -> int:
    """CAN CRC-15 (polynomial 0x4599, initial 0) over a bit string ``"0101…"`` (SOF to end of data)."""
    crc = 0
    head = len(bits) % 8
    for ch in bits[:head]:
        nxt = (ch == "1") ^ ((crc >> 14) & 1)
        crc = (crc << 1) & 0x7FFF
        if nxt:
            crc ^= CRC15_POLY
    for i in range(head, len(bits), 8):
        crc = ((crc << 8) & 0x7FFF) ^ _CRC_TABLE[((crc >> 7) ^ int(bits[i:i + 8], 2)) & 0xFF]
    return crc


def stuffed_region(arbitration_id: int, data: bytes, extended: bool = False, remote: bool = False,
                   dlc: int | None = None) -> str:
    """The bits from SOF to the end of the CRC, before stuffing, as a ``"0101…"`` string."""
    n = len(data) if dlc is None else dlc
    if extended:
        head = "0" + format(arbitration_id >> 18, "011b") + "11" + format(arbitration_id & 0x3FFFF, "018b") \
            + str(int(remote)) + "00" + format(n, "04b")
    else:
        head = "0" + format(arbitration_id, "011b") + str(int(remote)) + "00" + format(n, "04b")
    body = head + ("" if remote else "".join(format(b, "08b") for b in data))
    return body + format(crc15(body), "015b")


def count_stuff_bits(bits: str) -> int:
    """Number of stuff bits a transmitter inserts into ``bits``.

    Runs of equal bits are handled whole: a run of L bits that follows a stuff bit of its own
    level (``carry`` = 1) triggers a stuff after 5 − carry bits, then after every further 5.
    """
    stuff, carry = 0, 0
    for run in _RUNS.finditer(bits):
        length = run.end() - run.start()
        first = 5 - carry
        if length >= first:
            extra = (length - first) // 5
            stuff += 1 + extra
            carry = 1 if (length - first) % 5 == 0 else 0
        else:
            carry = 0
    return stuff


@lru_cache(maxsize=16384)
def _frame_bits(arbitration_id: int, data: bytes, extended: bool, remote: bool, dlc: int) -> int:
    region = stuffed_region(arbitration_id, data, extended, remote, dlc)
    return len(region) + count_stuff_bits(region) + UNSTUFFED_TAIL_BITS


def frame_bits(msg: can.Message) -> int:
    """Exact length of one data/remote frame on the wire [bit], stuffing and intermission included."""
    return _frame_bits(msg.arbitration_id, bytes(msg.data), bool(msg.is_extended_id), bool(msg.is_remote_frame),
                       int(msg.dlc))


def frame_bits_bounds(n_bytes: int, extended: bool = False) -> tuple[int, int]:
    """(no stuffing, worst-case stuffing) frame length [bit] of an ``n_bytes`` frame (Davis et al. 2007)."""
    g = 54 if extended else 34
    base = g + 8 * n_bytes + UNSTUFFED_TAIL_BITS
    return base, base + (g + 8 * n_bytes - 1) // 4


def cycle_bits(n_modules: int, with_force: bool = True, worst: bool = False) -> int:
    """Bits per control cycle of the mrm protocol: SYNC, n feedback, n commands, the force frame."""
    idx = 1 if worst else 0
    bits = frame_bits_bounds(2)[idx] + n_modules * (frame_bits_bounds(8)[idx] + frame_bits_bounds(4)[idx])
    if with_force:
        bits += frame_bits_bounds(7)[idx]
    return bits


def cycle_bits_cia402(n_modules: int, with_force: bool = True, worst: bool = False) -> int:
    """Bits per control cycle of the CiA 402 profile: SYNC (1-byte counter), per module RPDO1 (4 bytes)
    + TPDO1 (8) + TPDO2 (8), and the mrm force frame."""
    idx = 1 if worst else 0
    per_module = frame_bits_bounds(4)[idx] + 2 * frame_bits_bounds(8)[idx]
    bits = frame_bits_bounds(1)[idx] + n_modules * per_module
    if with_force:
        bits += frame_bits_bounds(7)[idx]
    return bits


def bus_load(total_bits: int, duration_s: float, bitrate: int) -> float:
    """Fraction of the bus time used."""
    return total_bits / (duration_s * bitrate) if duration_s > 0 else float("nan")


EXACT_EVERY = 16
""":class:`FrameBitsSampler` counts one frame in this many (per kind) exactly."""


class FrameBitsSampler:
    """Frame lengths for a live bus-load figure at a fraction of :func:`frame_bits`' cost.

    :func:`frame_bits` (the CRC and the stuffing, in Python) cost ≈ 25 µs a frame: on can_bridge's
    receive path at 500 Hz, ≈ 0.1-0.3 ms a cycle (cProfile of `mrm can-bench rate500 --realtime`,
    session 10). Stuffing depends on the data only through a few bits, so per kind of frame
    (identifier, format, length) the first :data:`EXACT_EVERY` frames and then one in
    :data:`EXACT_EVERY` are counted exactly, and the others at that kind's mean of the exact ones
    (tests/can/test_busload.py: within 0.5 % of the exact total on cyclic traffic). The offline
    figures (``mrm can-bench``'s log summary, ``mrm bench --only can``) stay exact.
    """

    def __init__(self, exact_every: int = EXACT_EVERY) -> None:
        if exact_every < 1:
            raise ValueError(f"exact_every must be >= 1, got {exact_every}")
        self.exact_every = int(exact_every)
        self._kinds: dict[tuple[int, bool, bool, int], list[int]] = {}   # kind -> [frames seen, exact n, exact sum]

    def bits(self, msg: can.Message) -> float:
        """The frame's length [bit]: exact, or its kind's mean exact length."""
        key = (msg.arbitration_id, bool(msg.is_extended_id), bool(msg.is_remote_frame), int(msg.dlc))
        k = self._kinds.get(key)
        if k is None:
            k = self._kinds[key] = [0, 0, 0]
        k[0] += 1
        if k[1] < self.exact_every or k[0] % self.exact_every == 0:
            b = frame_bits(msg)
            k[1] += 1
            k[2] += b
            return float(b)
        return k[2] / k[1]
