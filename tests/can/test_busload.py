"""Exact CAN frame bit counts: CRC and stuffing against independent bit-level constructions."""

from __future__ import annotations

import random

import can
from mrm_hw_bridge.protocol.busload import (
    count_stuff_bits, crc15, cycle_bits, frame_bits, frame_bits_bounds, stuffed_region,
)


def _crc15_reference(bits: str) -> int:
    """Polynomial long division over GF(2): remainder of M(x)·x^15 by x^15+x^14+x^10+x^8+x^7+x^4+x^3+1."""
    g = (1 << 15) | 0x4599
    m = int(bits, 2) << 15 if bits else 0
    for shift in range(len(bits) - 1, -1, -1):
        if m >> (shift + 15) & 1:
            m ^= g << shift
    return m


def _stuff(bits: str) -> str:
    """Literal transmitter: insert the opposite bit after five equal ones."""
    out, run, last = [], 0, None
    for b in bits:
        out.append(b)
        run = run + 1 if b == last else 1
        last = b
        if run == 5:
            s = "1" if b == "0" else "0"
            out.append(s)
            last, run = s, 1
    return "".join(out)


def test_crc_matches_long_division_and_clears_the_remainder() -> None:
    rng = random.Random(1)
    for _ in range(300):
        bits = "".join(rng.choice("01") for _ in range(rng.randint(1, 83)))
        c = crc15(bits)
        assert c == _crc15_reference(bits)
        assert _crc15_reference(bits + format(c, "015b")) == 0  # message + CRC divides by G


def test_stuff_count_matches_a_literal_stuffer() -> None:
    rng = random.Random(2)
    cases = ["0" * 30, "1" * 17, "0000011110000", "0000000000", "01" * 20]
    cases += ["".join(rng.choice("0001111") for _ in range(rng.randint(1, 120))) for _ in range(500)]
    for bits in cases:
        stuffed = _stuff(bits)
        assert "000000" not in stuffed and "111111" not in stuffed
        assert count_stuff_bits(bits) == len(stuffed) - len(bits)


def test_frame_lengths_within_the_theoretical_bounds() -> None:
    rng = random.Random(3)
    for _ in range(500):
        n = rng.randint(0, 8)
        msg = can.Message(arbitration_id=rng.randint(0, 0x7FF), data=bytes(rng.randint(0, 255) for _ in range(n)),
                          is_extended_id=False)
        lo, hi = frame_bits_bounds(n)
        assert lo <= frame_bits(msg) <= hi
        assert len(stuffed_region(msg.arbitration_id, bytes(msg.data))) == 34 + 8 * n
    assert frame_bits_bounds(8) == (111, 135)


def test_known_frame() -> None:
    # id 0, 8 zero bytes: long zero runs, so many stuff bits (computed by the literal stuffer)
    msg = can.Message(arbitration_id=0, data=bytes(8), is_extended_id=False)
    region = stuffed_region(0, bytes(8))
    assert frame_bits(msg) == len(_stuff(region)) + 13


def test_cycle_budget() -> None:
    # SYNC(2 B) + n·(feedback 8 B + command 4 B) + force 7 B
    assert cycle_bits(7) == 63 + 7 * (111 + 79) + 103
    assert cycle_bits(2, worst=True) == frame_bits_bounds(2)[1] + 2 * (135 + frame_bits_bounds(4)[1]) + frame_bits_bounds(7)[1]
    assert cycle_bits(7) * 1000 > 0.7e6  # 7 modules at 1 kHz do not fit in 70 % of 1 Mbit/s


def test_sampled_frame_bits_track_the_exact_total_on_cyclic_traffic():
    """FrameBitsSampler against frame_bits on a 1 kHz-like stream of SYNC, feedback and command frames with
    varying payloads: the total within 0.5 %, every value within each kind's exact range; exact_every=1
    is exact frame by frame."""
    from mrm_hw_bridge.protocol.busload import FrameBitsSampler

    rng = random.Random(3)
    kinds = [(0x010, 2), (0x181, 8), (0x182, 8), (0x201, 4), (0x202, 4), (0x290, 7)]
    frames = [can.Message(arbitration_id=i, data=bytes(rng.getrandbits(8) for _ in range(n)), is_extended_id=False)
              for _ in range(2000) for i, n in kinds]
    sampler, exact1 = FrameBitsSampler(), FrameBitsSampler(exact_every=1)
    est = [sampler.bits(f) for f in frames]
    exact = [frame_bits(f) for f in frames]
    assert abs(sum(est) - sum(exact)) / sum(exact) < 0.005
    for (i, n) in kinds:
        lo, hi = frame_bits_bounds(n)
        assert all(lo <= e <= hi for e, f in zip(est, frames) if f.arbitration_id == i)
    assert [exact1.bits(f) for f in frames[:300]] == exact[:300]
    try:
        FrameBitsSampler(0)
    except ValueError:
        pass
    else:
        raise AssertionError("exact_every 0 accepted")
