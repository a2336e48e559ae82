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

**Background timers** (:meth:`MrmNode.create_background_timer`, e.g. ``/diagnostics`` at 1 Hz, the enable
poll): in a process with a cycle timer the loop adopts them too and runs at most one — the most overdue —
right after a tick, in the slack before the next one. Measured before (1 kHz, composed, 15 s): the four
nodes' 1 Hz statuses fell due together, ≈ 0.8 ms of work in one burst, and most slipped ticks were the
one before each second of the run (cycle ≡ 999 mod 1000); the CAN bench at 500 Hz missed its ticks at
≡ 425-435 mod 500. Without a cycle timer (lockstep) they stay rclpy timers.

Firing: at most once per wake-up, on the monotonic grid ``start + k·period``; a tick the loop was too
late for is not fired twice (as rclpy's timers skip missed periods: the bridge works out which tick
is due from the clock, :class:`mrm_common.bridge_run.BridgeRun`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

from mrm_common.errors import MrmError

_NEVER = 2**63 - 1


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
        self.cancelled = False
        self.fired = 0
        self.skipped = 0
        """Periods the loop was too late for (not fired: the next fire is on the grid point after now)."""

    def adopt(self) -> None:
        """The spin loop fires this timer from now on: the rclpy timer standing in for it is cancelled."""
        if self.fallback is not None:
            self.fallback.cancel()
        self.adopted = True
        if not self.cancelled:
            self.next_ns = self.now_ns() + self.period_ns

    def cancel(self) -> None:
        """Never fire again (as rclpy's ``Timer.cancel``)."""
        self.cancelled = True
        self.next_ns = _NEVER
        if self.fallback is not None:
            self.fallback.cancel()

    def is_canceled(self) -> bool:
        return self.cancelled

    def align(self, origin_monotonic_ns: int) -> bool:
        """Fire on the grid ``origin + k·period`` [ns, monotonic] from now on (the next point after now), as the
        bridge's run asks at its start (:class:`mrm_common.bridge_run.TickSource`); True if it will. A timer not
        adopted (the rclpy timer standing in) keeps its own phase: rclpy timers cannot be re-phased."""
        if self.cancelled or not self.adopted:
            return False
        now = self.now_ns()
        k = max(0, (now - int(origin_monotonic_ns)) // self.period_ns + 1)
        self.next_ns = int(origin_monotonic_ns) + k * self.period_ns
        return True

    def fire_if_due(self, now_ns: int) -> bool:
        """Call the callback if its time came (``now_ns`` [ns], monotonic); True if it was called."""
        if now_ns < self.next_ns or self.cancelled:
            return False
        behind = (now_ns - self.next_ns) // self.period_ns
        self.skipped += behind
        self.next_ns += (behind + 1) * self.period_ns
        self.fired += 1
        self.callback()
        return True


def run_background(timers: list[CycleTimer], now_ns: int) -> bool:
    """Fire the most overdue of ``timers`` that is due at ``now_ns`` [ns] (at most one); True if one ran."""
    due = [t for t in timers if t.next_ns <= now_ns]
    if not due:
        return False
    return min(due, key=lambda t: t.next_ns).fire_if_due(now_ns)


def next_due_ns(timers: Iterable[CycleTimer]) -> int | None:
    """The earliest next fire time of ``timers`` [ns, monotonic], or None without any."""
    return min((t.next_ns for t in timers if not t.cancelled), default=None)
