"""The one safety supervisor of every mrm bridge (sim_bridge, can_bridge). ROS-free.

The supervisor sits between the players' effort commands and the actuators.
Each control tick the bridge calls :meth:`SafetySupervisor.output`, which
returns the joint-output torque to apply over the next period, always finite
and within ``±limits.effort``. Rules, in priority order:

1. **estop** (latched): torque off (0 N·m) from the next tick on. Only an explicit
   ``estop = false`` clears the latch, and torque comes back only after a new
   ``enable = true`` after that.
2. **disabled** (the start state, or ``enable = false``): torque off.
3. **compliant stop** (force monitor): the human force ``|f|`` exceeded the assumed
   bound b_f for ``force_trip_cycles`` consecutive ticks (or is not finite). All
   joints go to the safe torque (damping) so the human can move the arm freely
   and the controllers stop pushing; latched until the next ``enable = true``.
4. **command lifetime** (watchdog): a late command is not a fault. The torque for the
   period starting at cycle stamp t_c is the joint's newest command; if that one is
   older than t_c (the command for t_c is late or lost) it is *held* (zero-order hold,
   counted per joint: ``held_cycles``, the longest hold) for up to ``command_lifetime_s``.
   Only a command older than the lifetime is *stale*: the joint gets the safe torque, and
   once its controller has delivered ``arm_after_commands`` commands since the last
   enable this latches it in damping until the next ``enable = true`` (a killed
   controller is detected; a restarted one resumes only after enable). Before that,
   during the start-up transient, the damping is not latched. No command yet: damping.
5. **velocity limit**: ``|q̇| > limits.velocity`` → safe torque on that joint.
6. **position limit**: outside ``[position_low, position_high]`` the part of the
   command that drives further out is removed and damping added.
7. **torque limit**: every output is clipped to ``±limits.effort``.

Safe torque = joint damping ``τ = −d·q̇`` clipped to the limits (not zero, which
would drop a loaded chain); 0 where q̇ is not finite. Commands are accepted only
when finite and stamped on the tick grid, not in the future, newer than the last one and
not older than the lifetime; rejected ones are counted by reason.

Why hold and not extrapolate: the players' command is the output of a feedback law on a
sampled state; extrapolating it (first order from the last two) amplifies its
sample-to-sample noise and chattering (the sliding-mode part switches sign) and can leave
the range the controller would ever command, while a zero-order hold applies a torque the
controller did command a few periods ago -- what CiA 402 drives and ros2_control hardware
interfaces do with a missing set point (the target stays until replaced).

Where the default lifetime comes from (:data:`DEFAULT_COMMAND_LIFETIME_S`, 10 ms): the
actuator's own command watchdog (the module firmware, ``module_emulator``'s
``command_timeout_s`` = 20 ms) cuts the torque (uncontrolled: a loaded chain drops); the
bridge has to decide first, with damping, and one period of frames in flight plus the
module's one-period detection lag fit in the other half. Dynamics: a held torque that is
wrong by Δτ for L seconds moves a joint of inertia J by at most Δτ·L²/(2·J); see
docs/graph.md ("Command lifetime") for the figures of the shipped robots.

"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np

from mrm_common.errors import ConfigError, SafetyError
from mrm_common.scenario import Scenario

DISABLED, ENABLED, ESTOP, COMPLIANT_STOP = "disabled", "enabled", "estop", "compliant_stop"
"""Supervisor states (:attr:`SafetySupervisor.state`)."""

MODE_OFF, MODE_COMMAND, MODE_DAMPING = "off", "command", "damping"

DEFAULT_COMMAND_LIFETIME_S = 0.01
"""Default command lifetime [s]: half the module-side command timeout (20 ms); see the module docstring."""


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, joint output side (n joints).

    Attributes:
        effort: torque limit [N·m], > 0.
        velocity: speed limit [rad/s], > 0.
        position_low, position_high: position range [rad].
        damping: safe-torque damping d [N·m·s/rad], >= 0.
    """

    effort: np.ndarray
    velocity: np.ndarray
    position_low: np.ndarray
    position_high: np.ndarray
    damping: np.ndarray

    def __post_init__(self) -> None:
        n = len(np.atleast_1d(self.effort))
        for name in ("effort", "velocity", "position_low", "position_high", "damping"):
            v = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if v.shape != (n,):
                raise ConfigError(f"safety.{name}", f"must have {n} elements, got {v.size}")
            if not np.all(np.isfinite(v)) and name not in ("position_low", "position_high"):
                raise ConfigError(f"safety.{name}", f"must be finite, got {v.tolist()}")
            object.__setattr__(self, name, v)
        if np.any(self.effort <= 0) or np.any(self.velocity <= 0):
            raise ConfigError("safety.effort", "effort and velocity limits must be > 0")
        if np.any(self.damping < 0):
            raise ConfigError("safety.damping", f"must be >= 0, got {self.damping.tolist()}")
        if np.any(self.position_low >= self.position_high):
            raise ConfigError("safety.position_low", "must be < position_high for every joint")

    @property
    def n(self) -> int:
        return int(self.effort.size)


@dataclass(frozen=True)
class SafetyConfig:
    """Timing and force-monitor settings.

    Attributes:
        period_ns: control period T [ns].
        command_lifetime_s: a command is held for at most this long past its own cycle [s]
            (>= 0; 0 = no hold, a late command expires at once); older = stale.
        force_bound_n: b_f, the assumed bound on the human force [N] (inf = off).
        force_trip_cycles: consecutive ticks above b_f before the compliant stop.
        arm_after_commands: accepted commands of a joint (since enable) before its watchdog latches.
    """

    period_ns: int
    command_lifetime_s: float = DEFAULT_COMMAND_LIFETIME_S
    force_bound_n: float = math.inf
    force_trip_cycles: int = 3
    arm_after_commands: int = 20

    def __post_init__(self) -> None:
        if self.period_ns <= 0:
            raise ConfigError("safety.period_ns", f"must be > 0, got {self.period_ns}")
        if not (math.isfinite(self.command_lifetime_s) and 0.0 <= self.command_lifetime_s <= 3600.0):
            raise ConfigError("safety.command_lifetime_s", f"must be in [0, 3600] s, got {self.command_lifetime_s}")
        if not self.force_bound_n > 0:
            raise ConfigError("safety.force_bound_n", f"must be > 0, got {self.force_bound_n}")
        if self.force_trip_cycles < 1:
            raise ConfigError("safety.force_trip_cycles", f"must be >= 1, got {self.force_trip_cycles}")
        if self.arm_after_commands < 1:
            raise ConfigError("safety.arm_after_commands", f"must be >= 1, got {self.arm_after_commands}")

    @property
    def lifetime_ns(self) -> int:
        """The command lifetime [ns]."""
        return int(round(self.command_lifetime_s * 1e9))

    @property
    def lifetime_periods(self) -> int:
        """Whole periods a command may be held (``floor(lifetime / T)``)."""
        return self.lifetime_ns // self.period_ns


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
class _Slot:
    effort: float = 0.0
    stamp_ns: int | None = None
    stale_latched: bool = False
    accepted: int = 0  # commands accepted since the last enable
    hold: int = 0  # consecutive cycles the current command has been held


@dataclass
class SafetyCounters:
    """Event counters for diagnostics."""

    rejected: Counter = field(default_factory=Counter)
    held: Counter = field(default_factory=Counter)
    """Per joint (1-based): cycles its command was held (late for its cycle, within the lifetime)."""
    longest_hold: Counter = field(default_factory=Counter)
    """Per joint: the longest run of consecutive held cycles."""
    stale_events: int = 0
    clipped: int = 0
    force_trips: int = 0
    refused_enables: int = 0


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
        self.origin_ns = int(origin_ns)
        self.state = DISABLED
        self.estop_latched = False
        self.counters = SafetyCounters()
        self._slots = [_Slot() for _ in range(limits.n)]
        self._force_over = 0
        self.estop_at_ns: int | None = None
        self.torque_off_at_ns: int | None = None
        self.stale_at_ns: dict[int, int] = {}
        self.last_modes: list[str] = [MODE_OFF] * limits.n
        self._published: deque[int] = deque(maxlen=config.lifetime_periods + 2)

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
        self._force_over = 0
        for s in self._slots:
            s.stale_latched = False
            s.accepted = 0
        self.stale_at_ns.clear()

    def set_origin(self, origin_ns: int) -> None:
        """Stamp of tick 0 (the bridge's first cycle; forgets the published cycles of a previous run)."""
        self.origin_ns = int(origin_ns)
        self._published.clear()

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
        reason = self._check_command(joint_index, effort, stamp_ns, now_ns, oldest_ns)
        if reason is not None:
            self.counters.rejected[reason] += 1
            return reason
        slot = self._slots[joint_index - 1]
        slot.effort, slot.stamp_ns = float(effort), int(stamp_ns)
        slot.accepted += 1
        return None

    def note_published(self, stamp_ns: int) -> None:
        """The bridge published the sample of cycle ``stamp_ns`` (players can answer it).

        Once a bridge notes its published cycles, the lifetime counts them only: a cycle the
        bridge itself skipped (nothing published, no player could answer it) never shortens a
        command's life; a command goes stale when ``lifetime_periods + 1`` published cycles
        after its own went unanswered. Without notes the lifetime is plain time.
        """
        self._published.append(int(stamp_ns))

    def oldest_within_lifetime(self, ref_ns: int) -> int:
        """The oldest command stamp still within the lifetime at cycle ``ref_ns`` (see :meth:`note_published`)."""
        pub = self._published
        if not pub:
            return ref_ns - self.config.lifetime_ns
        m = self.config.lifetime_periods + 1
        return pub[-m] if len(pub) >= m else pub[0]

    def _check_command(self, joint_index: int, effort: float, stamp_ns: int, now_ns: int,
                       oldest_ns: int | None) -> str | None:
        if not isinstance(joint_index, int) or not 1 <= joint_index <= self.limits.n:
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
        last = self._slots[joint_index - 1].stamp_ns
        if last is not None and stamp_ns <= last:
            return "old"
        return None

    def observe_force(self, force: np.ndarray) -> None:
        """Force monitor for b_f: call once per tick with the human force [N] (base_link)."""
        f = np.asarray(force, dtype=float).reshape(-1)
        with np.errstate(over="ignore"):
            norm = float(np.linalg.norm(f)) if f.size and np.all(np.isfinite(f)) else math.inf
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
        v = np.asarray(velocity, dtype=float).reshape(-1)
        if v.size != self.limits.n:
            return np.zeros(self.limits.n)
        with np.errstate(invalid="ignore", over="ignore"):
            tau = -self.limits.damping * v
        tau = np.where(np.isfinite(tau), tau, 0.0)
        return np.clip(tau, -self.limits.effort, self.limits.effort)

    def output(self, cycle_ns: int, position: np.ndarray, velocity: np.ndarray,
               oldest_ns: int | None = None) -> SafetyOutput:
        """The torque for the period starting at cycle stamp ``cycle_ns``, given the measured q [rad], q̇ [rad/s].

        The command for that period is the one stamped ``cycle_ns`` (answering that cycle's
        sample); an older one is held (counted) while it is not older than the lifetime
        (``oldest_ns``, default :meth:`oldest_within_lifetime`).
        """
        n = self.limits.n
        lim = self.limits
        q = np.asarray(position, dtype=float).reshape(-1)
        if q.size != n:
            q = np.full(n, np.nan)
        v = np.asarray(velocity, dtype=float).reshape(-1)
        if v.size != n:
            v = np.full(n, np.nan)
        damp = self.safe_torque(v)
        if self.state in (DISABLED, ESTOP):
            if self.state == ESTOP and self.torque_off_at_ns is None:
                self.torque_off_at_ns = int(cycle_ns)
            self.last_modes = [MODE_OFF] * n
            return SafetyOutput(np.zeros(n), list(self.last_modes), [self.state] * n, self.state)
        out = np.zeros(n)
        modes, reasons = [MODE_COMMAND] * n, [""] * n
        if oldest_ns is None:
            oldest_ns = self.oldest_within_lifetime(cycle_ns)
        held = self.counters.held
        for i, slot in enumerate(self._slots):
            if self.state == COMPLIANT_STOP:
                out[i], modes[i], reasons[i] = damp[i], MODE_DAMPING, COMPLIANT_STOP
                continue
            stale = slot.stamp_ns is not None and slot.stamp_ns < oldest_ns
            if stale and not slot.stale_latched and slot.accepted >= self.config.arm_after_commands:
                slot.stale_latched = True
                self.counters.stale_events += 1
                self.stale_at_ns[i + 1] = int(cycle_ns)
            if stale and not slot.stale_latched:
                out[i], modes[i], reasons[i] = damp[i], MODE_DAMPING, "stale_unarmed"
                slot.hold = 0
                continue
            if slot.stale_latched or slot.stamp_ns is None:
                out[i], modes[i] = damp[i], MODE_DAMPING
                reasons[i] = "stale" if slot.stale_latched else "no_command"
                slot.hold = 0
                continue
            if slot.stamp_ns < cycle_ns:  # late for its cycle, within the lifetime: hold it (counted)
                slot.hold += 1
                held[i + 1] += 1
                if slot.hold > self.counters.longest_hold[i + 1]:
                    self.counters.longest_hold[i + 1] = slot.hold
                reasons[i] = "held"
            else:
                slot.hold = 0
            if not math.isfinite(v[i]) or abs(v[i]) > lim.velocity[i]:
                out[i], modes[i], reasons[i] = damp[i], MODE_DAMPING, "velocity_limit"
                continue
            e = slot.effort
            if math.isfinite(q[i]):
                if q[i] > lim.position_high[i] and e > 0:
                    e, reasons[i] = 0.0 + min(damp[i], 0.0), "position_limit"
                elif q[i] < lim.position_low[i] and e < 0:
                    e, reasons[i] = 0.0 + max(damp[i], 0.0), "position_limit"
            if abs(e) > lim.effort[i]:
                self.counters.clipped += 1
                reasons[i] = reasons[i] or "torque_limit"
            out[i] = e
        out = np.where(np.isfinite(out), out, 0.0)
        out = np.clip(out, -lim.effort, lim.effort)
        self.last_modes = modes
        return SafetyOutput(out, modes, reasons, self.state)

    def last_command_stamp(self, joint_index: int) -> int | None:
        """Stamp of the newest accepted command of a joint (1-based) [ns], or None."""
        return self._slots[joint_index - 1].stamp_ns

    # ---- diagnostics ---------------------------------------------------------
    @property
    def held_cycles(self) -> int:
        """Joint-cycles a command was held (all joints, since start)."""
        return int(sum(self.counters.held.values()))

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
            "stale_events": str(self.counters.stale_events),
            "command_lifetime_s": f"{self.config.command_lifetime_s:g}",
            "held_cycles": str(self.held_cycles),
            "longest_hold_cycles": str(max(self.counters.longest_hold.values(), default=0)),
            "clipped_commands": str(self.counters.clipped),
            "force_trips": str(self.counters.force_trips),
            "refused_enables": str(self.counters.refused_enables),
        }
        for reason, count in sorted(self.counters.rejected.items()):
            kv[f"rejected_{reason}"] = str(count)
        for j in range(1, self.limits.n + 1):
            kv[f"joint_{j}_held_cycles"] = str(self.counters.held[j])
        for j, t in sorted(self.stale_at_ns.items()):
            kv[f"joint_{j}_stale_at_ns"] = str(t)
        if self.estop_at_ns is not None:
            kv["estop_at_ns"] = str(self.estop_at_ns)
        if self.torque_off_at_ns is not None:
            kv["torque_off_at_ns"] = str(self.torque_off_at_ns)
        return kv


def limits_from_robot(robot, damping: float | None = None, effort_scale: float = 1.0) -> JointLimits:
    """JointLimits from a :class:`mrm_description.robot_spec.RobotSpec` (duck-typed ``modules``).

    Uses each module's ``effort_limit`` [N·m] (× ``effort_scale``), ``velocity_limit`` [rad/s] and
    ``lower``/``upper`` [rad]. The safe-torque damping is ``damping`` [N·m·s/rad] when given, else
    the module's ``safe_damping`` if it has one, else 5 % of its effort limit per rad/s.
    """
    eff, vel, lo, hi, d = [], [], [], [], []
    for m in robot.modules:
        e = float(m.effort_limit) * effort_scale
        eff.append(e)
        vel.append(float(getattr(m, "velocity_limit", 10.0)))
        lo.append(float(getattr(m, "lower", -math.inf)))
        hi.append(float(getattr(m, "upper", math.inf)))
        d.append(float(damping) if damping is not None else float(getattr(m, "safe_damping", 0.05 * e)))
    return JointLimits(np.array(eff), np.array(vel), np.array(lo), np.array(hi), np.array(d))


def supervisor_for(scenario: Scenario, robot, period_ns: int, command_lifetime_s: float = DEFAULT_COMMAND_LIFETIME_S,
                   damping: float | None = None, force_trip_cycles: int = 3,
                   arm_after_commands: int = 20) -> SafetySupervisor:
    """The safety supervisor of every bridge for a scenario's robot: the robot's limits (effort ×
    ``control.effort_limit_scale``), b_f = ``human.force_bound_n``, period T = ``period_ns`` [ns], the
    command lifetime [s] and the watchdog's arming count (damping None = the modules' safe damping)."""
    limits = limits_from_robot(robot, damping=damping, effort_scale=scenario["control"]["effort_limit_scale"])
    cfg = SafetyConfig(period_ns=period_ns, command_lifetime_s=command_lifetime_s,
                       force_bound_n=float(scenario["human"]["force_bound_n"]), force_trip_cycles=force_trip_cycles,
                       arm_after_commands=arm_after_commands)
    return SafetySupervisor(limits, cfg)
