"""CommandWait: an emulator waits for its controllers' late answers instead of holding them (ROS-free).

Real time, a command that misses its tick is *held* by the supervisor (the joint keeps the previous
torque for one more period): on hardware there is no other choice, time goes on. An emulator's
time is its own (:attr:`mrm_common.bridge_cycle.BridgeCycle.slips`): when the machine running the
graph is too slow for the controllers to answer within the period, the emulated robot and human
can wait for the answer, their time slipping (``slipped_cycles``, ``real_time_factor`` < 1), as a
simulator under load runs slower than real time. Then the run shows what the control law does,
not what the machine's lateness does to it, and says how far from real time it ran.

The wait is bounded (``command_wait_s``) and only for a joint that is answering: one whose newest
command is still within the command lifetime. A dead or silent controller is not waited for: it
is held, expired and latched stale as on hardware (:mod:`mrm_common.safety`), at the same count of
published cycles. Every tick that waited is counted (``waited_cycles``): on hardware each of them
would have been a held command.
"""

from __future__ import annotations

from collections.abc import Sequence


class CommandWait:
    """The bounded wait of one emulator for the answers to its newest sample.

    Args:
        wait_s: the longest wait at one tick [s] (0 = never wait: hold, as hardware).
    """

    def __init__(self, wait_s: float) -> None:
        if not wait_s >= 0.0:
            raise ValueError(f"wait_s must be >= 0, got {wait_s!r}")
        self.wait_s = float(wait_s)
        self.since: float | None = None
        """Wall time [s] the current wait began (None: not waiting)."""
        self.waited_cycles = 0
        """Ticks at which the emulation waited for at least one answer (hardware: a held command each)."""
        self.timeouts = 0
        """Waits that ended at ``wait_s`` without every answer (then held, as on hardware)."""
        self.total_s = 0.0
        self.worst_s = 0.0

    @property
    def enabled(self) -> bool:
        return self.wait_s > 0.0

    @property
    def waiting(self) -> bool:
        return self.since is not None

    def hold_tick(self, now_s: float, awaited: Sequence[int]) -> bool:
        """At a tick that is due: True = do not step yet (wait for the joints in ``awaited``: those
        answering whose command for the newest sample is missing); False = step now (nothing to wait
        for, or the wait reached ``wait_s``; a wait that ends is accounted here)."""
        if not self.enabled:
            return False
        if awaited:
            if self.since is None:
                self.since = now_s
                return True
            if now_s - self.since < self.wait_s:
                return True
            self.timeouts += 1
        self._end(now_s)
        return False

    def _end(self, now_s: float) -> None:
        if self.since is None:
            return
        waited = now_s - self.since
        self.since = None
        self.waited_cycles += 1
        self.total_s += waited
        self.worst_s = max(self.worst_s, waited)

    def values(self) -> dict[str, str]:
        """Key values for ``/diagnostics`` (only when enabled)."""
        if not self.enabled:
            return {}
        return {"waited_cycles": str(self.waited_cycles), "wait_timeouts": str(self.timeouts),
                "wait_worst_ms": f"{self.worst_s * 1e3:.2f}"}

    def summary(self) -> dict:
        """For the bridge's stats file."""
        return {"command_wait_s": self.wait_s, "waited_cycles": self.waited_cycles, "wait_timeouts": self.timeouts,
                "wait_total_s": self.total_s, "wait_worst_ms": self.worst_s * 1e3}
