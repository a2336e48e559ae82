"""CommandWait alone: when an emulator waits, how long, and what it counts."""

from __future__ import annotations

import pytest

from mrm_common.command_wait import CommandWait


def test_waits_while_answers_are_awaited_then_accounts_the_wait():
    w = CommandWait(0.010)
    assert w.hold_tick(1.000, [2]) and w.waiting  # the tick is due, joint 2 has not answered
    assert w.hold_tick(1.004, [2])
    assert not w.hold_tick(1.006, []) and not w.waiting  # the answer came 6 ms later
    assert w.waited_cycles == 1 and w.timeouts == 0
    assert w.total_s == pytest.approx(0.006) and w.worst_s == pytest.approx(0.006)


def test_the_wait_is_bounded_and_a_timeout_is_counted():
    w = CommandWait(0.010)
    assert w.hold_tick(2.0, [1, 2])
    assert w.hold_tick(2.0099, [1])
    assert not w.hold_tick(2.0101, [1])  # 10 ms: step with the held command
    assert w.timeouts == 1 and w.waited_cycles == 1 and w.worst_s == pytest.approx(0.0101)


def test_nothing_awaited_or_disabled_never_waits():
    w = CommandWait(0.010)
    assert not w.hold_tick(1.0, []) and w.waited_cycles == 0  # every answer in time: no wait counted
    off = CommandWait(0.0)
    assert not off.enabled and not off.hold_tick(1.0, [1]) and off.values() == {}
    with pytest.raises(ValueError, match="wait_s"):
        CommandWait(float("nan"))


def test_values_and_summary_report_the_counts():
    w = CommandWait(0.005)
    w.hold_tick(0.0, [1])
    w.hold_tick(0.002, [])
    assert w.values() == {"waited_cycles": "1", "wait_timeouts": "0", "wait_worst_ms": "2.00"}
    s = w.summary()
    assert s["waited_cycles"] == 1 and s["command_wait_s"] == 0.005 and s["wait_worst_ms"] == pytest.approx(2.0)
