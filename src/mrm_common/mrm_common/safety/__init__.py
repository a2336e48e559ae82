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
   A command older than the lifetime has *expired*: the joint gets the safe torque
   (``expired``, counted) until a fresh command comes: a stalled controller costs a
   brief damping, not a stop. A joint whose newest command is older than ``watchdog_s``
   is *stale*: once its controller has delivered ``arm_after_commands`` commands since
   the last enable this latches it in damping until the next ``enable = true`` (a killed
   controller is detected; a restarted one resumes only after enable). Before that,
   during the start-up transient, nothing latches. No command yet: damping.
5. **velocity limit**: ``|q̇| > limits.velocity`` → safe torque on that joint.
6. **position limit**: outside ``[position_low, position_high]`` the part of the
   command that drives further out is removed and damping added.
7. **torque limit**: every output is clipped to ``±limits.effort``.

Safe torque = joint damping ``τ = −d·q̇`` clipped to the limits (not zero, which
would drop a loaded chain); 0 where q̇ is not finite. Commands are accepted only
when finite and stamped on the tick grid, not in the future, newer than the last one and
not older than the lifetime; rejected ones are counted by reason.

The package, one concept a module (every name is importable from ``mrm_common.safety``):

- :mod:`~mrm_common.safety.limits`: :class:`JointLimits`, :func:`limits_from_robot`;
- :mod:`~mrm_common.safety.config`: :class:`SafetyConfig`, :data:`DEFAULT_COMMAND_LIFETIME_S`;
- :mod:`~mrm_common.safety.command_lifetime`: the newest command per joint, its checks, its lifetime
  and hold bookkeeping (rule 4's data);
- :mod:`~mrm_common.safety.supervisor`: :class:`SafetySupervisor` (the rules above, the states),
  :class:`SafetyOutput`, :class:`SafetyCounters`, :func:`supervisor_for` (from a scenario).
"""

from mrm_common.safety.command_lifetime import CommandLifetime, CommandSlot
from mrm_common.safety.config import DEFAULT_COMMAND_LIFETIME_S, DEFAULT_WATCHDOG_S, SafetyConfig
from mrm_common.safety.limits import JointLimits, limits_from_robot
from mrm_common.safety.supervisor import (
    COMPLIANT_STOP, DISABLED, ENABLED, ESTOP, MODE_COMMAND, MODE_DAMPING, MODE_OFF, SafetyCounters, SafetyOutput,
    SafetySupervisor, supervisor_for,
)

__all__ = ["COMPLIANT_STOP", "DEFAULT_COMMAND_LIFETIME_S", "DEFAULT_WATCHDOG_S", "DISABLED", "ENABLED", "ESTOP", "MODE_COMMAND",
           "MODE_DAMPING", "MODE_OFF", "CommandLifetime", "CommandSlot", "JointLimits", "SafetyConfig",
           "SafetyCounters", "SafetyOutput", "SafetySupervisor", "limits_from_robot", "supervisor_for"]
