"""RunGuard: when a launcher gives up waiting for a real-time run to finish (ROS-free).

A real-time run ends when its bridge has run the scenario's cycles. An emulation slower than real
time (``sim_bridge`` slips, or waits for late commands: ``real_time_factor`` < 1) takes longer than
the scenario's duration and must still be allowed to finish; a bridge that stopped advancing must
not hold the launcher forever. So the guard watches progress, not the clock: the run is given up
when the bridge's ``cycle`` (its ``/diagnostics``) has not advanced for ``stall_s``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

STALL_S = 30.0
"""Seconds without a new cycle from the bridge before a real-time run is given up (its diagnostics
come at 1 Hz by default; start-up to the first cycle is within it)."""


class RunGuard:
    """Progress watch of one real-time run.

    Args:
        stall_s: give up after this long without progress [s].
        now: wall clock [s].
    """

    def __init__(self, stall_s: float = STALL_S, now: Callable[[], float] = time.monotonic) -> None:
        self.stall_s = float(stall_s)
        self.now = now
        self.cycle: int | None = None
        self.since = now()

    def check(self, bridge_values: Mapping[str, str] | None) -> str | None:
        """Call periodically with the bridge's newest diagnostic values (None: none yet); returns why
        the run is to be given up, or None while it progresses."""
        t = self.now()
        try:
            cycle = int(bridge_values["cycle"]) if bridge_values and "cycle" in bridge_values else None
        except ValueError:
            cycle = None
        if cycle is not None and cycle != self.cycle:
            self.cycle, self.since = cycle, t
            return None
        if t - self.since > self.stall_s:
            at = "before its first cycle" if self.cycle is None else f"at cycle {self.cycle}"
            return f"the bridge made no progress for {self.stall_s:g} s ({at})"
        return None


def watch_run(step: Callable[[], None], bridge_done: Callable[[], bool],
              bridge_values: Callable[[], Mapping[str, str] | None], others_dead: Callable[[], Mapping[str, object]],
              interrupted: Callable[[], bool], guard: RunGuard | None, tag: str,
              say: Callable[[str], None] = lambda s: print(s, flush=True)) -> int:
    """A launcher's wait for its run (``mrm launch``, ``mrm can-bench``): ``step()`` (spin, sample) until the
    bridge is done or the launcher is interrupted; gives up when ``guard`` says the bridge stalled
    (exit code 0: the bridge's own code counts) or another process of the graph died (1).

    Args:
        bridge_values: the bridge's newest ``/diagnostics`` values (None: none yet).
        others_dead: the graph's other processes that have exited → their exit codes.
        guard: the progress watch (None in lockstep, where the bridge's own timeout ends a stuck run).
        tag: the launcher's log prefix.
    """
    while not interrupted() and not bridge_done():
        step()
        why = guard.check(bridge_values()) if guard is not None else None
        if why:
            say(f"[{tag}] {why}: stopping")
            return 0
        others = others_dead()
        if others:
            say(f"[{tag}] node(s) stopped unexpectedly: {dict(others)}; stopping the run")
            return 1
    return 0
