"""The control-rate timer of a bridge, fired by the process' own spin loop instead of rclpy's timer thread.

Why: rclpy's ``EventsExecutor`` runs its timers on a separate thread that wakes, queues an event and
wakes the executor's thread in turn — two thread wake-ups per tick. Measured here (a 1 kHz timer
with an empty callback, SCHED_OTHER, one process): 68-73 µs of CPU per tick, half of it on the timer
thread; a spin loop that waits in ``spin_once`` until the next tick is due and fires the callback
itself: 41 µs, and the tick is started by the thread that runs it (one wake-up). At 1 kHz that is
≈ 3 % of a core, on the process that paces the cycle.

:meth:`MrmNode.create_cycle_timer <mrm_common.ros.node.MrmNode.create_cycle_timer>` creates one; the
process' spin loop (:func:`mrm_common.ros.node.run_nodes`) *adopts* it: it cancels the rclpy timer
standing in for it and fires it itself (:func:`next_due_ns`, :meth:`CycleTimer.fire_if_due`). A node
spun by any other executor loop (tests, a foreign container) keeps the rclpy timer: same period, same
callback.

Firing: at most once per wake-up, on the monotonic grid ``start + k·period``; a tick the loop was too
late for is not fired twice (as rclpy's timers skip missed periods: the bridge works out which tick
is due from the clock, :class:`mrm_common.bridge_run.BridgeRun`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

from mrm_common.errors import MrmError


class CycleTimer:
    """A periodic callback on the monotonic clock.

    Args:
        period_ns: the period [ns] (> 0).
        callback: what to call each period (already guarded by the node).
        fallback: the rclpy timer that calls ``callback`` until the spin loop adopts this one (or None).
        now_ns: the monotonic clock [ns] (a test passes its own).
    """

    def __init__(self, period_ns: int, callback: Callable[[], None], fallback=None,
                 now_ns: Callable[[], int] = time.monotonic_ns) -> None:
        if int(period_ns) <= 0:
            raise MrmError(f"cycle timer: the period must be > 0 ns, got {period_ns}")
        self.period_ns = int(period_ns)
        self.callback = callback
        self.fallback = fallback
        self.now_ns = now_ns
        self.next_ns = now_ns() + self.period_ns
        self.adopted = False
        self.fired = 0
        self.skipped = 0
        """Periods the loop was too late for (not fired: the next fire is on the grid point after now)."""

    def adopt(self) -> None:
        """The spin loop fires this timer from now on: the rclpy timer standing in for it is cancelled."""
        if self.fallback is not None:
            self.fallback.cancel()
        self.adopted = True
        self.next_ns = self.now_ns() + self.period_ns

    def fire_if_due(self, now_ns: int) -> bool:
        """Call the callback if its time came (``now_ns`` [ns], monotonic); True if it was called."""
        if now_ns < self.next_ns:
            return False
        behind = (now_ns - self.next_ns) // self.period_ns
        self.skipped += behind
        self.next_ns += (behind + 1) * self.period_ns
        self.fired += 1
        self.callback()
        return True


def next_due_ns(timers: Iterable[CycleTimer]) -> int | None:
    """The earliest next fire time of ``timers`` [ns, monotonic], or None without any."""
    return min((t.next_ns for t in timers), default=None)
