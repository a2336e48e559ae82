"""The safety supervisor's rules and states (see :mod:`mrm_common.safety` for the rules in order).

:class:`SafetySupervisor` decides each tick's torque from the operator inputs (estop, enable), the
force monitor, the commands' lifetime (:class:`~mrm_common.safety.command_lifetime.CommandLifetime`)
and the joint limits; :func:`supervisor_for` configures it from a scenario and robot, the same for
every bridge.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from mrm_common.errors import SafetyError
from mrm_common.safety.command_lifetime import CommandLifetime
from mrm_common.safety.config import DEFAULT_COMMAND_LIFETIME_S, DEFAULT_WATCHDOG_S, SafetyConfig
from mrm_common.safety.limits import JointLimits, limits_from_robot
from mrm_common.scenario import Scenario

DISABLED, ENABLED, ESTOP, COMPLIANT_STOP = "disabled", "enabled", "estop", "compliant_stop"
"""Supervisor states (:attr:`SafetySupervisor.state`)."""

MODE_OFF, MODE_COMMAND, MODE_DAMPING = "off", "command", "damping"


@dataclass
class SafetyOutput:
    """One tick's decision.

    Attributes:
        effort: torque to apply per joint [N·m], finite, within the limits.
        modes: per joint ``off``, ``command`` or ``damping``.
        reasons: per joint why (``""`` when the command passed unchanged).
        state: supervisor state after this tick.
    """

    effort: np.ndarray
    modes: list[str]
    reasons: list[str]
    state: str


@dataclass
class SafetyCounters:
    """Event counters for diagnostics."""

    rejected: Counter = field(default_factory=Counter)
    held: Counter = field(default_factory=Counter)
    """Per joint (1-based): cycles its command was held (late for its cycle, within the lifetime)."""
    longest_hold: Counter = field(default_factory=Counter)
    """Per joint: the longest run of consecutive held cycles."""
    expired: Counter = field(default_factory=Counter)
    """Per joint: cycles it was damped because its newest command was past the lifetime (not latched)."""
    stale_events: int = 0
    clipped: int = 0
    force_trips: int = 0
    refused_enables: int = 0
    enables: int = 0
    """Enables applied (each clears the stale latches and restarts the watchdog's arming count)."""


def _floats(x, n: int) -> list[float]:
    """``x`` as n Python floats; n NaN if it does not hold n numbers."""
    a = np.asarray(x, dtype=float).reshape(-1)
    return a.tolist() if a.size == n else [math.nan] * n


class SafetySupervisor:
    """Watchdog and limiter between commands and actuators (see module docstring).

    Args:
        limits: per-joint limits.
        config: timing and force monitor.
        origin_ns: stamp of tick 0; commands must lie on ``origin + k·T``.
    """

    def __init__(self, limits: JointLimits, config: SafetyConfig, origin_ns: int = 0) -> None:
        self.limits = limits
        self.config = config
        self.state = DISABLED
        self.estop_latched = False
        self.counters = SafetyCounters()
        c = self.counters
        self.commands = CommandLifetime(limits.n, config, c.rejected, c.held, c.longest_hold, origin_ns)
        """Each joint's newest command and its lifetime (:mod:`mrm_common.safety.command_lifetime`)."""
        self._slots = self.commands.slots
        self._force_over = 0
        self.estop_at_ns: int | None = None
        self.torque_off_at_ns: int | None = None
        self.stale_at_ns: dict[int, int] = {}
        self.last_modes: list[str] = [MODE_OFF] * limits.n
        # the limits as Python floats: the tick works on n floats, where numpy's per-call overhead
        # (errstate, where, clip on 2-7 elements) cost ≈ 4× the tick itself (docs/benchmarks.md, session 8)
        self._effort = [float(x) for x in limits.effort]
        self._velocity = [float(x) for x in limits.velocity]
        self._low = [float(x) for x in limits.position_low]
        self._high = [float(x) for x in limits.position_high]
        self._damping = [float(x) for x in limits.damping]

    @property
    def origin_ns(self) -> int:
        """Stamp of tick 0 [ns] (commands lie on ``origin + k·T``)."""
        return self.commands.origin_ns

    # ---- operator inputs -------------------------------------------------
    def set_estop(self, stop: bool, now_ns: int) -> None:
        """estop = True latches torque off; False clears the latch (torque stays off until enable)."""
        if stop:
            if not self.estop_latched:
                self.estop_at_ns = int(now_ns)
                self.torque_off_at_ns = None
            self.estop_latched = True
            self.state = ESTOP
        elif self.estop_latched:
            self.estop_latched = False
            self.state = DISABLED

    def set_enable(self, enable: bool, now_ns: int) -> None:
        """enable = True starts applying commands (clears stale latches and the compliant stop).

        Raises:
            SafetyError: enable while the estop is latched (counted; state unchanged).
        """
        if not enable:
            if not self.estop_latched:
                self.state = DISABLED
            return
        if self.estop_latched:
            self.counters.refused_enables += 1
            raise SafetyError("enable refused: estop is latched (publish estop=false first)")
        self.state = ENABLED
        self.counters.enables += 1
        self._force_over = 0
        self.commands.new_run()
        self.stale_at_ns.clear()

    def set_origin(self, origin_ns: int) -> None:
        """Stamp of tick 0 (the bridge's first cycle; forgets the published cycles of a previous run)."""
        self.commands.set_origin(origin_ns)

    # ---- commands and force ---------------------------------------------
    def offer_command(self, joint_index: int, effort: float, stamp_ns: int, now_ns: int,
                      oldest_ns: int | None = None) -> str | None:
        """Offer player ``joint_index``'s command (1-based) received when the newest tick is ``now_ns``.

        ``oldest_ns``: the oldest stamp still within the lifetime (default
        :meth:`oldest_within_lifetime`: ``now − lifetime``, in published cycles once noted).

        Returns:
            None if accepted, else the reason it was dropped (also counted):
            ``joint``, ``not_finite``, ``off_grid``, ``future``, ``stale``, ``old``.
        """
        return self.commands.offer(joint_index, effort, stamp_ns, now_ns, oldest_ns)

    def note_published(self, stamp_ns: int) -> None:
        """The bridge published the sample of cycle ``stamp_ns`` (players can answer it).

        Once a bridge notes its published cycles, the lifetime counts them only: a cycle the
        bridge itself skipped (nothing published, no player could answer it) never shortens a
        command's life; a command goes stale when ``lifetime_periods + 1`` published cycles
        after its own went unanswered. Without notes the lifetime is plain time.
        """
        self.commands.note_published(stamp_ns)

    def oldest_within_lifetime(self, ref_ns: int) -> int:
        """The oldest command stamp still within the lifetime at cycle ``ref_ns`` (see :meth:`note_published`)."""
        return self.commands.oldest_within_lifetime(ref_ns)

    def observe_force(self, force: np.ndarray) -> None:
        """Force monitor for b_f: call once per tick with the human force [N] (base_link)."""
        f = np.asarray(force, dtype=float).reshape(-1).tolist()
        norm = math.hypot(*f) if f and all(map(math.isfinite, f)) else math.inf
        if norm > self.config.force_bound_n:
            self._force_over += 1
        else:
            self._force_over = 0
        if self._force_over >= self.config.force_trip_cycles and self.state == ENABLED:
            self.state = COMPLIANT_STOP
            self.counters.force_trips += 1

    # ---- the tick ----------------------------------------------------------
    def safe_torque(self, velocity: np.ndarray) -> np.ndarray:
        """Joint damping −d·q̇ within the limits; 0 where q̇ is not finite."""
        return np.array(self._damp(_floats(velocity, self.limits.n)))  # the wrong size: NaN → 0 each

    def _damp(self, v: list[float]) -> list[float]:
        """:meth:`safe_torque` on n Python floats."""
        out = []
        for vi, d, lim in zip(v, self._damping, self._effort):
            tau = -d * vi
            out.append(min(max(tau, -lim), lim) if math.isfinite(tau) else 0.0)
        return out

    def output(self, cycle_ns: int, position: np.ndarray, velocity: np.ndarray,
               oldest_ns: int | None = None) -> SafetyOutput:
        """The torque for the period starting at cycle stamp ``cycle_ns``, given the measured q [rad], q̇ [rad/s].

        The command for that period is the one stamped ``cycle_ns`` (answering that cycle's
        sample); an older one is held (counted) while it is not older than the lifetime
        (``oldest_ns``, default :meth:`oldest_within_lifetime`).
        """
        n = self.limits.n
        q = _floats(position, n)
        v = _floats(velocity, n)
        damp = self._damp(v)
        if self.state in (DISABLED, ESTOP):
            if self.state == ESTOP and self.torque_off_at_ns is None:
                self.torque_off_at_ns = int(cycle_ns)
            self.last_modes = [MODE_OFF] * n
            return SafetyOutput(np.zeros(n), list(self.last_modes), [self.state] * n, self.state)
        out = [0.0] * n
        modes, reasons = [MODE_COMMAND] * n, [""] * n
        if oldest_ns is None:
            oldest_ns = self.oldest_within_lifetime(cycle_ns)
        dead_before = self.commands.oldest_within_watchdog(cycle_ns)
        for i, slot in enumerate(self._slots):
            expired = slot.stamp_ns is not None and slot.stamp_ns < oldest_ns
            stale = slot.stamp_ns is not None and slot.stamp_ns < dead_before
            if stale and not slot.stale_latched and slot.accepted >= self.config.arm_after_commands:
                # latched and reported in the compliant stop too: a dead controller is news either way
                slot.stale_latched = True
                self.counters.stale_events += 1
                self.stale_at_ns[i + 1] = int(cycle_ns)
            if self.state == COMPLIANT_STOP:
                out[i], modes[i], reasons[i] = damp[i], MODE_DAMPING, COMPLIANT_STOP
                continue
            if expired and not slot.stale_latched:  # late past the lifetime: damped until a fresh command
                out[i], modes[i], reasons[i] = damp[i], MODE_DAMPING, "expired"
                self.counters.expired[i + 1] += 1
                slot.hold = 0
                continue
            if slot.stale_latched or slot.stamp_ns is None:
                out[i], modes[i] = damp[i], MODE_DAMPING
                reasons[i] = "stale" if slot.stale_latched else "no_command"
                slot.hold = 0
                continue
            if self.commands.count_hold(i, cycle_ns):  # late for its cycle, within the lifetime: held
                reasons[i] = "held"
            if not math.isfinite(v[i]) or abs(v[i]) > self._velocity[i]:
                out[i], modes[i], reasons[i] = damp[i], MODE_DAMPING, "velocity_limit"
                continue
            e = slot.effort
            if math.isfinite(q[i]):
                if q[i] > self._high[i] and e > 0:
                    e, reasons[i] = 0.0 + min(damp[i], 0.0), "position_limit"
                elif q[i] < self._low[i] and e < 0:
                    e, reasons[i] = 0.0 + max(damp[i], 0.0), "position_limit"
            if abs(e) > self._effort[i]:
                self.counters.clipped += 1
                reasons[i] = reasons[i] or "torque_limit"
            out[i] = e
        effort = [min(max(e, -lim), lim) if math.isfinite(e) else 0.0 for e, lim in zip(out, self._effort)]
        self.last_modes = modes
        return SafetyOutput(np.array(effort), modes, reasons, self.state)

    def last_command_stamp(self, joint_index: int) -> int | None:
        """Stamp of the newest accepted command of a joint (1-based) [ns], or None."""
        return self._slots[joint_index - 1].stamp_ns

    # ---- diagnostics ---------------------------------------------------------
    @property
    def held_cycles(self) -> int:
        """Joint-cycles a command was held (all joints, since start)."""
        return self.commands.held_cycles

    @property
    def stale_joints(self) -> list[int]:
        """Joints (1-based) latched in damping by the watchdog."""
        return [i + 1 for i, s in enumerate(self._slots) if s.stale_latched]

    def level(self) -> int:
        """Diagnostic level: 0 OK, 1 WARN (disabled / waiting), 2 ERROR (estop, stale, compliant stop)."""
        if self.state in (ESTOP, COMPLIANT_STOP) or self.stale_joints:
            return 2
        if self.state == DISABLED or MODE_DAMPING in self.last_modes:
            return 1
        return 0

    def status(self) -> dict[str, str]:
        """Key values for /diagnostics."""
        kv = {
            "supervisor_state": self.state,
            "estop_latched": str(self.estop_latched).lower(),
            "modes": ",".join(self.last_modes),
            "stale_joints": ",".join(map(str, self.stale_joints)),
            "watchdog_armed": ",".join(str(i + 1) for i, sl in enumerate(self._slots)
                                       if sl.accepted >= self.config.arm_after_commands),
            "stale_events": str(self.counters.stale_events),
            "command_lifetime_s": f"{self.config.command_lifetime_s:g}",
            "watchdog_s": f"{self.config.watchdog_s:g}",
            "expired_cycles": str(sum(self.counters.expired.values())),
            "held_cycles": str(self.held_cycles),
            "longest_hold_cycles": str(max(self.counters.longest_hold.values(), default=0)),
            "clipped_commands": str(self.counters.clipped),
            "force_trips": str(self.counters.force_trips),
            "refused_enables": str(self.counters.refused_enables),
            "enables": str(self.counters.enables),
        }
        for reason, count in sorted(self.counters.rejected.items()):
            kv[f"rejected_{reason}"] = str(count)
        for j in range(1, self.limits.n + 1):
            kv[f"joint_{j}_held_cycles"] = str(self.counters.held[j])
            kv[f"joint_{j}_expired_cycles"] = str(self.counters.expired[j])
        for j, t in sorted(self.stale_at_ns.items()):
            kv[f"joint_{j}_stale_at_ns"] = str(t)
        if self.estop_at_ns is not None:
            kv["estop_at_ns"] = str(self.estop_at_ns)
        if self.torque_off_at_ns is not None:
            kv["torque_off_at_ns"] = str(self.torque_off_at_ns)
        return kv


def supervisor_for(scenario: Scenario, robot, period_ns: int, command_lifetime_s: float = DEFAULT_COMMAND_LIFETIME_S,
                   damping: float | None = None, force_trip_cycles: int = 3,
                   arm_after_commands: int = 20, watchdog_s: float = DEFAULT_WATCHDOG_S) -> SafetySupervisor:
    """The safety supervisor of every bridge for a scenario's robot: the robot's limits (effort ×
    ``control.effort_limit_scale``), b_f = ``human.force_bound_n``, period T = ``period_ns`` [ns], the
    command lifetime and the watchdog [s] and the watchdog's arming count (damping None = the modules'
    safe damping)."""
    limits = limits_from_robot(robot, damping=damping, effort_scale=scenario["control"]["effort_limit_scale"])
    cfg = SafetyConfig(period_ns=period_ns, command_lifetime_s=command_lifetime_s, watchdog_s=watchdog_s,
                       force_bound_n=float(scenario["human"]["force_bound_n"]), force_trip_cycles=force_trip_cycles,
                       arm_after_commands=arm_after_commands)
    return SafetySupervisor(limits, cfg)
