"""Bridge timing, ROS-free: sensor → command latency (publish of joint_states(k) → receipt of all commands for k) and the bridge's own ticks."""

from __future__ import annotations

import gc
import time

import numpy as np


def sorted_percentile(values: list[float], q: float) -> float:
    """The ``q``-th percentile of ascending ``values`` with numpy's default (linear) interpolation."""
    pos = (len(values) - 1) * q / 100.0
    lo = int(pos)
    hi = min(lo + 1, len(values) - 1)
    return values[lo] + (values[hi] - values[lo]) * (pos - lo)


class LatencyStats:
    """Tracks per-cycle publish times and command receipts (perf_counter ns) for n players.

    A cycle is keyed by its sample's stamp [ns] (what a command carries): the stamp of cycle k is
    not ``origin + k·T`` once an emulator slipped (:mod:`mrm_common.bridge_run`). The newest
    ``keep`` published cycles are tracked."""

    def __init__(self, n: int, keep: int = 64) -> None:
        self.n = n
        self.keep = keep
        self._pub: dict[int, int] = {}
        self._got: dict[int, set[int]] = {}
        self.samples_us: list[float] = []
        np.percentile(np.arange(8.0), [50, 99])  # the first call costs ≈ 30 ms (lazy set-up): not in the cycle
        self._window: list[float] = []
        self.complete_cycles = 0

    def published(self, k: int, t_ns: int) -> None:
        """Cycle ``k`` (its stamp) was published at ``t_ns``."""
        self._pub[k] = t_ns
        self._got[k] = set()
        while len(self._pub) > self.keep:  # dicts keep insertion order: the oldest first
            old = next(iter(self._pub))
            del self._pub[old]
            self._got.pop(old, None)

    def command(self, k: int, joint: int, t_ns: int) -> bool:
        """Record a command for cycle ``k`` (its stamp); True when it completed the cycle (all n players answered)."""
        got = self._got.get(k)
        if got is None or joint in got:
            return False
        got.add(joint)
        if len(got) == self.n:
            dt = (t_ns - self._pub[k]) * 1e-3
            self.samples_us.append(dt)
            self._window.append(dt)
            self.complete_cycles += 1
            return True
        return False

    def missing(self, k: int) -> list[int]:
        got = self._got.get(k, set())
        return [j for j in range(1, self.n + 1) if j not in got]

    def values(self) -> dict[str, str]:
        """Key values for diagnostics over the cycles since the last call.

        Called in the bridge's thread once a second: the window (a second of cycles) is sorted in place
        and read like ``np.percentile`` (linear): ≈ 85 µs for 1000 cycles against ≈ 165 µs through numpy
        (the list's conversion; 104-132 µs in the running bridge on a slow host state), whose cost on top
        of the cycle made the bridge's tick after each /diagnostics slip at 1 kHz."""
        w, self._window = self._window, []
        if not w:
            return {"latency_cycles": "0"}
        w.sort()
        return {"latency_cycles": str(len(w)), "latency_p50_us": f"{sorted_percentile(w, 50):.1f}",
                "latency_p99_us": f"{sorted_percentile(w, 99):.1f}", "latency_max_us": f"{w[-1]:.1f}"}

    def summary(self) -> dict[str, float]:
        if not self.samples_us:
            return {"latency_samples": 0}
        a = np.asarray(self.samples_us)
        p50, p99, p999 = np.percentile(a, [50, 99, 99.9])
        return {"latency_samples": int(a.size), "latency_p50_us": float(p50), "latency_p99_us": float(p99),
                "latency_p999_us": float(p999), "latency_max_us": float(a.max())}


class TickMonitor:
    """The bridge's own timing: missed ticks (and where), the longest gap between timer
    callbacks, the longest callback and the longest GC pause (to tell a stalled machine from
    slow work)."""

    def __init__(self, keep: int = 500) -> None:
        self.missed_count = 0
        self.missed_at: list[int] = []
        self.slipped_count = 0
        self.slipped_at: list[int] = []
        self.keep = keep
        self._last = 0
        self.worst_busy = (0, -1)  # [ns], tick
        self.worst_gap = (0, -1)
        self.gc_worst_ms = 0.0
        self._gc_t0 = 0.0
        self.armed = False  # GC pauses count from the run's start (start-up collections do not matter)
        gc.callbacks.append(self._on_gc)

    def _on_gc(self, phase: str, _info: dict) -> None:
        if phase == "start":
            self._gc_t0 = time.perf_counter()
        elif self.armed:
            self.gc_worst_ms = max(self.gc_worst_ms, (time.perf_counter() - self._gc_t0) * 1e3)

    def enter(self) -> int:
        return time.perf_counter_ns()

    def exit(self, t_in: int, k: int) -> None:
        busy = time.perf_counter_ns() - t_in
        gap = t_in - self._last if self._last else 0
        self._last = t_in
        if busy > self.worst_busy[0]:
            self.worst_busy = (busy, k)
        if gap > self.worst_gap[0]:
            self.worst_gap = (gap, k)

    def missed(self, k: int) -> None:
        self.missed_count += 1
        if len(self.missed_at) < self.keep:
            self.missed_at.append(k)

    def slipped(self, k: int, periods: int) -> None:
        """An emulator slipped ``periods`` ticks after cycle ``k`` (its own lateness: not integrated)."""
        self.slipped_count += periods
        if len(self.slipped_at) < self.keep:
            self.slipped_at.append(k)

    def summary(self) -> dict:
        return {"missed_at": self.missed_at, "slipped_cycles": self.slipped_count, "slipped_at": self.slipped_at,
                "worst_tick_busy_us": self.worst_busy[0] * 1e-3,
                "worst_tick_busy_at": self.worst_busy[1], "worst_tick_gap_us": self.worst_gap[0] * 1e-3,
                "worst_tick_gap_at": self.worst_gap[1], "worst_gc_pause_ms": self.gc_worst_ms}
