"""mrm_common.safety.command_lifetime: the newest command per joint, its checks, hold and lifetime."""

from __future__ import annotations

from collections import Counter

import pytest

from mrm_common.safety import CommandLifetime, SafetyConfig

T = 1_000_000  # 1 kHz


def book(lifetime_s: float = 0.003, n: int = 2) -> CommandLifetime:
    return CommandLifetime(n, SafetyConfig(period_ns=T, command_lifetime_s=lifetime_s), Counter(), Counter(), Counter())


@pytest.mark.parametrize("joint,effort,stamp,now,reason", [
    (0, 1.0, 0, 0, "joint"), (3, 1.0, 0, 0, "joint"), (1, float("nan"), 0, 0, "not_finite"),
    (1, "x", 0, 0, "not_finite"), (1, 1.0, T // 2, T, "off_grid"), (1, 1.0, 2 * T, T, "future"),
    (1, 1.0, 0, 10 * T, "stale"),
])
def test_rejections_are_counted_by_reason(joint, effort, stamp, now, reason):
    b = book()
    assert b.offer(joint, effort, stamp, now) == reason
    assert b.rejected == Counter({reason: 1}) and all(s.stamp_ns is None for s in b.slots)


def test_a_command_not_newer_than_the_last_is_old():
    b = book()
    assert b.offer(1, 1.0, 2 * T, 2 * T) is None
    assert b.offer(1, 2.0, 2 * T, 2 * T) == "old" and b.offer(1, 2.0, T, 2 * T) == "old"
    assert b.slots[0].effort == 1.0 and b.slots[0].accepted == 1


def test_lifetime_counts_published_cycles_once_noted():
    b = book(lifetime_s=0.003)  # 3 periods
    assert b.oldest_within_lifetime(10 * T) == 7 * T  # plain time before any note
    for k in (0, 1, 2, 5, 9):  # the bridge skipped 3, 4, 6, 7, 8
        b.note_published(k * T)
    assert b.oldest_within_lifetime(9 * T) == 1 * T  # 3 published cycles back from the newest, not 6 T
    b.set_origin(0)
    assert b.oldest_within_lifetime(9 * T) == 6 * T


def test_hold_runs_are_counted_per_joint_with_the_longest():
    b = book()
    b.offer(1, 1.0, 0, 0)
    b.offer(2, 1.0, 0, 0)
    assert b.count_hold(0, 0) is False  # answers its own cycle
    assert [b.count_hold(0, k * T) for k in (1, 2)] == [True, True]
    b.offer(1, 1.0, 3 * T, 3 * T)
    assert b.count_hold(0, 3 * T) is False and b.count_hold(0, 4 * T) is True
    assert b.count_hold(1, T) is True
    assert b.held == Counter({1: 3, 2: 1}) and b.longest_hold == Counter({1: 2, 2: 1}) and b.held_cycles == 4
    b.slots[0].stale_latched = True
    b.new_run()
    assert not b.slots[0].stale_latched and b.slots[0].accepted == 0
