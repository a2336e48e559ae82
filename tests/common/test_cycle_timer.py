"""CycleTimer: fires on the monotonic grid, once per due period, skips (and counts) periods it was late for;
adopting it cancels the rclpy timer standing in for it; the spin loop waits in the executor until the tick."""

from __future__ import annotations

import pytest

from mrm_common.errors import MrmError
from mrm_common.ros.cycle_timer import CycleTimer, next_due_ns, run_background
from mrm_common.ros.node import _spin_once

P = 1_000_000


class Clock:
    def __init__(self) -> None:
        self.t = 5_000_000_000

    def __call__(self) -> int:
        return self.t


class FakeRclpyTimer:
    def __init__(self) -> None:
        self.cancelled = False

    def cancel(self) -> None:
        self.cancelled = True


def test_fires_once_per_period_on_the_grid_and_skips_what_it_was_late_for():
    clock, calls = Clock(), []
    fallback = FakeRclpyTimer()
    t = CycleTimer(P, lambda: calls.append(clock.t), fallback, now_ns=clock)
    t.adopt()
    assert fallback.cancelled and t.adopted
    start = clock.t
    assert not t.fire_if_due(clock.t + P - 1)
    for k in range(1, 6):                       # on time, with jitter inside the period
        clock.t = start + k * P + 300_000
        assert t.fire_if_due(clock.t) and not t.fire_if_due(clock.t)
    assert t.next_ns == start + 6 * P and t.skipped == 0
    clock.t = start + 9 * P + 10                # late by 3 periods and a bit: one fire, 3 skipped
    assert t.fire_if_due(clock.t)
    assert t.skipped == 3 and t.next_ns == start + 10 * P and t.fired == 6 and len(calls) == 6


def test_a_period_must_be_positive():
    with pytest.raises(MrmError, match="> 0"):
        CycleTimer(0, lambda: None)


class FakeExecutor:
    def __init__(self, clock: Clock, event_at: int | None = None) -> None:
        self.clock, self.event_at, self.waits = clock, event_at, []

    def spin_once(self, timeout_sec: float) -> None:
        self.waits.append(timeout_sec)
        wake = self.clock.t + int(timeout_sec * 1e9)
        if self.event_at is not None and self.event_at < wake:  # an event wakes the executor first
            self.clock.t, self.event_at = self.event_at, None
        else:
            self.clock.t = wake


def test_the_spin_loop_waits_in_the_executor_until_the_tick_then_fires_it():
    clock, calls = Clock(), []
    t = CycleTimer(P, lambda: calls.append(clock.t), None, now_ns=clock)
    t.adopt()
    due = t.next_ns
    ex = FakeExecutor(clock, event_at=clock.t + 400_000)
    _spin_once(ex, [t], now_ns=clock)   # an event came first: no tick yet
    assert calls == [] and ex.waits[-1] == pytest.approx(1e-3)
    _spin_once(ex, [t], now_ns=clock)   # the rest of the period, then the tick
    assert calls == [due] and ex.waits[-1] == pytest.approx(0.6e-3)
    assert next_due_ns([t]) == due + P and next_due_ns([]) is None
    ex2 = FakeExecutor(clock)
    _spin_once(ex2, [], now_ns=clock)   # no cycle timer: the plain wait for an event
    assert ex2.waits == [pytest.approx(0.1)]


def test_align_puts_the_next_fire_on_the_origin_grid():
    clock = Clock()
    t = CycleTimer(P, lambda: None, None, now_ns=clock)
    t.adopt()
    origin = clock.t - 2 * P - 123_456          # the run started 2.12 periods ago
    t.align(origin)
    assert t.next_ns == origin + 3 * P          # the next grid point after now
    t.align(clock.t)                            # started now: the next tick one period on
    assert t.next_ns == clock.t + P
    clock.t += 5 * P + 40_000                   # a wake-up 40 µs after a tick counts that tick
    assert t.fire_if_due(clock.t) and t.skipped == 4 and t.next_ns == clock.t - 40_000 + P


def test_background_timers_run_after_a_tick_one_per_tick_most_overdue_first():
    clock, calls = Clock(), []
    tick = CycleTimer(P, lambda: calls.append("tick"), None, now_ns=clock)
    bg = [CycleTimer(1000 * P, lambda i=i: calls.append(f"diag{i}"), None, now_ns=clock) for i in range(3)]
    for t in [tick, *bg]:
        t.adopt()
    bg[2].next_ns -= 5          # the most overdue of the three once they fall due together
    ex = FakeExecutor(clock)
    for _ in range(999):
        _spin_once(ex, [tick], bg, now_ns=clock)
    assert calls == ["tick"] * 999
    calls.clear()
    for _ in range(4):
        _spin_once(ex, [tick], bg, now_ns=clock)
    assert calls == ["tick", "diag2", "tick", "diag0", "tick", "diag1", "tick"]
    assert run_background(bg, clock.t) is False    # none due now


def test_a_cancelled_timer_never_fires_and_cancels_its_stand_in():
    clock, calls = Clock(), []
    fallback = FakeRclpyTimer()
    t = CycleTimer(P, lambda: calls.append(1), fallback, now_ns=clock)
    t.cancel()
    assert fallback.cancelled and t.is_canceled()
    t.adopt()
    t.align(clock.t)
    clock.t += 10 * P
    assert not t.fire_if_due(clock.t) and calls == [] and next_due_ns([t]) is None
    assert run_background([t], clock.t) is False
