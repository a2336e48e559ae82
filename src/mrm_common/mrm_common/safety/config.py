"""Timing and force-monitor settings of the safety supervisor, and the default command lifetime.

Where the default lifetime comes from (:data:`DEFAULT_COMMAND_LIFETIME_S`, 10 ms): the
actuator's own command watchdog (the module firmware, ``module_emulator``'s
``command_timeout_s`` = 20 ms) cuts the torque (uncontrolled: a loaded chain drops); the
bridge has to decide first, with damping, and one period of frames in flight plus the
module's one-period detection lag fit in the other half. Dynamics: a held torque that is
wrong by Δτ for L seconds moves a joint of inertia J by at most Δτ·L²/(2·J); see
docs/graph.md ("Command lifetime") for the figures of the shipped robots.

Where the default watchdog comes from (:data:`DEFAULT_WATCHDOG_S`, 100 ms): a joint whose newest
command is older than the lifetime is damped at once, and gets its controller's torque back with
the next fresh command: a stall of the controllers' process (a loaded machine without real-time
scheduling stalls 10-30 ms) is a brief damping, not a stop. Only a joint silent for the watchdog
time is taken as a dead controller and latched in damping until the next enable. 100 ms is the
default process-data watchdog of EtherCAT slaves (the SyncManager watchdog), the field's usual
line between a late and a lost master; at the shipped rates it is 20-100 periods.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mrm_common.errors import ConfigError

DEFAULT_COMMAND_LIFETIME_S = 0.01
"""Default command lifetime [s]: half the module-side command timeout (20 ms); see the module docstring."""

DEFAULT_WATCHDOG_S = 0.1
"""Default watchdog [s]: a joint's newest command older than this latches it (see the module docstring)."""


@dataclass(frozen=True)
class SafetyConfig:
    """Timing and force-monitor settings.

    Attributes:
        period_ns: control period T [ns].
        command_lifetime_s: a command is held for at most this long past its own cycle [s]
            (>= 0; 0 = no hold, a late command expires at once); older = expired (damped until a
            fresh command comes).
        watchdog_s: a joint whose newest command is older than this [s, >= the lifetime] is stale:
            latched in damping until the next enable (its controller is taken as dead).
        force_bound_n: b_f, the assumed bound on the human force [N] (inf = off).
        force_trip_cycles: consecutive ticks above b_f before the compliant stop.
        arm_after_commands: accepted commands of a joint (since enable) before its watchdog latches.
    """

    period_ns: int
    command_lifetime_s: float = DEFAULT_COMMAND_LIFETIME_S
    watchdog_s: float = DEFAULT_WATCHDOG_S
    force_bound_n: float = math.inf
    force_trip_cycles: int = 3
    arm_after_commands: int = 20

    def __post_init__(self) -> None:
        if self.period_ns <= 0:
            raise ConfigError("safety.period_ns", f"must be > 0, got {self.period_ns}")
        if not (math.isfinite(self.command_lifetime_s) and 0.0 <= self.command_lifetime_s <= 3600.0):
            raise ConfigError("safety.command_lifetime_s", f"must be in [0, 3600] s, got {self.command_lifetime_s}")
        if not (math.isfinite(self.watchdog_s) and self.command_lifetime_s <= self.watchdog_s <= 3600.0):
            raise ConfigError("safety.watchdog_s", f"must be in [command_lifetime_s = {self.command_lifetime_s:g}, "
                                                   f"3600] s, got {self.watchdog_s}")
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

    @property
    def watchdog_ns(self) -> int:
        """The watchdog [ns]."""
        return int(round(self.watchdog_s * 1e9))

    @property
    def watchdog_periods(self) -> int:
        """Whole periods a joint may stay without a fresh command before it latches (``floor(watchdog / T)``)."""
        return self.watchdog_ns // self.period_ns
