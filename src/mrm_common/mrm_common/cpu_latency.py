"""A PM QoS request for the CPUs' wake-up latency while a real-time run lasts (ROS-free).

Linux keeps an idle CPU in the deepest idle state whose exit latency the PM QoS requests allow.
Writing a target latency [µs] as a 32-bit integer to ``/dev/cpu_dma_latency`` and keeping the file
open holds that bound for the whole system until the file is closed (the kernel's PM QoS interface;
``cyclictest`` of rt-tests holds 0 µs by default for the same reason). With 0 an idle CPU polls
instead of halting. On a virtual machine a halted vCPU is descheduled by the host, and its wake-up
for the next control tick can come milliseconds late; a polling one wakes in microseconds.

Measured on the 2-vCPU development VM (a SCHED_FIFO thread sleeping to a 1 kHz grid with 0.5 ms of
work per tick, 4 × 5 s alternating, nothing else running): ticks more than 0.5 ms late 5-10 of 5000
with the request at 0 µs, 4-50 without; p99 lateness 36-73 µs against 114-499 µs; the whole graph
slipped 76-221 ticks in 10 s with it, 371-2575 without (docs/graph.md, "Wake-up latency"). A busy
machine does not idle, so there it changes little. The cost is power: the idle CPUs spin.

The request needs write access to the device (root, or a udev rule granting a group); without it
the run goes on without the bound and says so.
"""

from __future__ import annotations

import os
import struct

DEVICE = "/dev/cpu_dma_latency"
"""The kernel's PM QoS device for the CPU wake-up latency."""


class CpuLatencyRequest:
    """Holds ``target_us`` on :data:`DEVICE` from :meth:`hold` until :meth:`release`.

    Args:
        target_us: the wake-up latency bound [µs], ≥ 0; < 0 = make no request.
        path: the device (a test passes a plain file).

    Attributes:
        held: the bound is held now.
        refusal: why the last :meth:`hold` could not hold it ("" if it did or was not asked to).
    """

    def __init__(self, target_us: int, path: str = DEVICE) -> None:
        self.target_us = int(target_us)
        self.path = path
        self._fd: int | None = None
        self.refusal = ""

    @property
    def wanted(self) -> bool:
        return self.target_us >= 0

    @property
    def held(self) -> bool:
        return self._fd is not None

    def hold(self) -> bool:
        """Open the device and write the bound (idempotent); False if not wanted or not permitted."""
        if not self.wanted or self.held:
            return self.held
        try:
            fd = os.open(self.path, os.O_WRONLY)
        except OSError as exc:
            self.refusal = f"{self.path}: {exc.strerror or exc}"
            return False
        try:
            os.write(fd, struct.pack("=i", self.target_us))
        except OSError as exc:
            os.close(fd)
            self.refusal = f"{self.path}: {exc.strerror or exc}"
            return False
        self._fd, self.refusal = fd, ""
        return True

    def release(self) -> None:
        """Close the device: the kernel drops the request (idempotent)."""
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)

    def __del__(self) -> None:   # a request dropped without release must not outlive its owner
        self.release()

    def status(self) -> str:
        """For ``/diagnostics``: ``0 us`` when held, ``off``, or ``refused: …``."""
        if self.held:
            return f"{self.target_us} us"
        if not self.wanted:
            return "off"
        return f"refused: {self.refusal}" if self.refusal else "not held"
