"""The command lifetime (rule 4 of :mod:`mrm_common.safety`): each joint's newest command and how long it is held.

A late command is not a fault. The torque for the period starting at cycle stamp t_c is the
joint's newest accepted command; if that one is older than t_c it is *held* (zero-order hold,
counted per joint, with the longest run of held cycles) while it is not older than the lifetime;
an older one has *expired* (the supervisor damps the joint until a fresh command comes), and one
older than the watchdog is *stale* (the supervisor latches the joint in damping, :mod:`.supervisor`).

Commands are accepted only when finite and stamped on the tick grid (``origin + k·T``), not in the
future, newer than the joint's last one and not older than the lifetime; rejected ones are counted
by reason. The lifetime counts published cycles once the bridge notes them
(:meth:`CommandLifetime.note_published`): a cycle the bridge itself skipped never shortens a
command's life. Without notes it is plain time.

Why hold and not extrapolate: the players' command is the output of a feedback law on a
sampled state; extrapolating it (first order from the last two) amplifies its
sample-to-sample noise and chattering (the sliding-mode part switches sign) and can leave
the range the controller would ever command, while a zero-order hold applies a torque the
controller did command a few periods ago -- what CiA 402 drives and ros2_control hardware
interfaces do with a missing set point (the target stays until replaced).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass

from mrm_common.safety.config import SafetyConfig


@dataclass
class CommandSlot:
    """One joint's newest accepted command and its bookkeeping."""

    effort: float = 0.0
    """The command [N·m]."""
    stamp_ns: int | None = None
    """Its cycle stamp [ns] (None: no command yet)."""
    stale_latched: bool = False
    """The watchdog latched the joint in damping (until the next enable)."""
    accepted: int = 0
    """Commands accepted since the last enable."""
    hold: int = 0
    """Consecutive cycles the current command has been held."""


class CommandLifetime:
    """The newest command of each of ``n`` joints, its checks and its hold/lifetime bookkeeping.

    Args:
        n: joints.
        config: period T and command lifetime.
        rejected, held, longest_hold: counters to update (per reason; per joint, 1-based) — the
            supervisor's :class:`~mrm_common.safety.supervisor.SafetyCounters` hands in its own.
        origin_ns: stamp of tick 0 [ns].
    """

    def __init__(self, n: int, config: SafetyConfig, rejected: Counter, held: Counter, longest_hold: Counter,
                 origin_ns: int = 0) -> None:
        self.config = config
        self.slots = [CommandSlot() for _ in range(n)]
        self.origin_ns = int(origin_ns)
        self.rejected, self.held, self.longest_hold = rejected, held, longest_hold
        self._published: deque[int] = deque(maxlen=max(config.lifetime_periods, config.watchdog_periods) + 2)

    def set_origin(self, origin_ns: int) -> None:
        """Stamp of tick 0 (forgets the published cycles of a previous run)."""
        self.origin_ns = int(origin_ns)
        self._published.clear()

    def new_run(self) -> None:
        """On enable: no joint latched stale, no command counted towards arming the watchdog."""
        for s in self.slots:
            s.stale_latched = False
            s.accepted = 0

    def note_published(self, stamp_ns: int) -> None:
        """The bridge published the sample of cycle ``stamp_ns``: from now on the lifetime counts those."""
        self._published.append(int(stamp_ns))

    def oldest_within_lifetime(self, ref_ns: int) -> int:
        """The oldest command stamp still within the lifetime at cycle ``ref_ns``: ``ref − lifetime``, or,
        once cycles are noted, the stamp ``lifetime_periods`` published cycles before the newest."""
        return self._oldest(ref_ns, self.config.lifetime_ns, self.config.lifetime_periods)

    def oldest_within_watchdog(self, ref_ns: int) -> int:
        """The oldest command stamp not yet stale at cycle ``ref_ns`` (as :meth:`oldest_within_lifetime`,
        with the watchdog for the lifetime)."""
        return self._oldest(ref_ns, self.config.watchdog_ns, self.config.watchdog_periods)

    def _oldest(self, ref_ns: int, span_ns: int, span_periods: int) -> int:
        pub = self._published
        if not pub:
            return ref_ns - span_ns
        m = span_periods + 1
        return pub[-m] if len(pub) >= m else pub[0]

    def offer(self, joint_index: int, effort: float, stamp_ns: int, now_ns: int,
              oldest_ns: int | None = None) -> str | None:
        """Accept joint ``joint_index``'s (1-based) command, or return why not (counted):
        ``joint``, ``not_finite``, ``off_grid``, ``future``, ``stale``, ``old``."""
        reason = self.check(joint_index, effort, stamp_ns, now_ns, oldest_ns)
        if reason is not None:
            self.rejected[reason] += 1
            return reason
        slot = self.slots[joint_index - 1]
        slot.effort, slot.stamp_ns = float(effort), int(stamp_ns)
        slot.accepted += 1
        return None

    def check(self, joint_index: int, effort: float, stamp_ns: int, now_ns: int,
              oldest_ns: int | None) -> str | None:
        """Why the command would be rejected, or None (nothing is changed or counted)."""
        if not isinstance(joint_index, int) or not 1 <= joint_index <= len(self.slots):
            return "joint"
        try:
            if not math.isfinite(effort):
                return "not_finite"
        except TypeError:
            return "not_finite"
        T = self.config.period_ns
        if (stamp_ns - self.origin_ns) % T != 0:
            return "off_grid"
        if stamp_ns > now_ns:
            return "future"
        if oldest_ns is None:
            oldest_ns = self.oldest_within_lifetime(now_ns)
        if stamp_ns < oldest_ns:
            return "stale"
        last = self.slots[joint_index - 1].stamp_ns
        if last is not None and stamp_ns <= last:
            return "old"
        return None

    def count_hold(self, i: int, cycle_ns: int) -> bool:
        """Joint ``i`` (0-based) applies its command in cycle ``cycle_ns``: True (counted) if that command
        is older than the cycle (held); False (the hold run ends) if it answers this cycle."""
        slot = self.slots[i]
        if slot.stamp_ns is not None and slot.stamp_ns < cycle_ns:
            slot.hold += 1
            self.held[i + 1] += 1
            if slot.hold > self.longest_hold[i + 1]:
                self.longest_hold[i + 1] = slot.hold
            return True
        slot.hold = 0
        return False

    @property
    def held_cycles(self) -> int:
        """Joint-cycles a command was held (all joints, since start)."""
        return int(sum(self.held.values()))
