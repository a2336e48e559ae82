"""CpuLatencyRequest: the PM QoS wake-up latency request a real-time run holds (on a plain file here)."""

from __future__ import annotations

import os
import struct

import pytest

from mrm_common.cpu_latency import CpuLatencyRequest


def test_hold_writes_the_bound_as_a_32_bit_integer_and_release_closes(tmp_path):
    dev = tmp_path / "cpu_dma_latency"
    dev.write_bytes(b"")
    req = CpuLatencyRequest(7, str(dev))
    assert req.wanted and not req.held and req.status() == "not held"
    assert req.hold() and req.held
    fd = req._fd
    assert struct.unpack("=i", dev.read_bytes()) == (7,)   # what the kernel reads: one native int32
    assert req.status() == "7 us"
    assert req.hold() and dev.read_bytes() == struct.pack("=i", 7)   # idempotent: written once
    req.release()
    assert not req.held
    with pytest.raises(OSError):
        os.fstat(fd)   # the descriptor is closed: the kernel drops the request
    req.release()   # idempotent


def test_no_request_below_zero(tmp_path):
    dev = tmp_path / "dev"
    dev.write_bytes(b"")
    req = CpuLatencyRequest(-1, str(dev))
    assert not req.wanted and not req.hold() and dev.read_bytes() == b"" and req.status() == "off"


def test_a_refused_request_says_which_device_and_why(tmp_path):
    req = CpuLatencyRequest(0, str(tmp_path / "missing"))
    assert not req.hold() and not req.held
    assert "missing" in req.refusal and "No such file" in req.refusal
    assert req.status().startswith("refused: ")


def test_a_dropped_request_closes_its_device(tmp_path):
    dev = tmp_path / "cpu_dma_latency"
    dev.write_bytes(b"")
    req = CpuLatencyRequest(0, str(dev))
    assert req.hold()
    fd = req._fd
    link = f"/proc/self/fd/{fd}"
    assert os.readlink(link) == str(dev)
    del req
    assert not (os.path.lexists(link) and os.readlink(link) == str(dev))   # closed (the number may be reused)
