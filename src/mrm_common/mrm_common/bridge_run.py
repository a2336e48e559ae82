"""The run lifecycle of every mrm bridge (sim_bridge, can_bridge), written once and ROS-free.

A bridge is a :class:`BridgeCycle` (what one cycle does: the plant, or SYNC/feedback/command
frames on a CAN bus) driven by a :class:`BridgeRun` (when cycles happen and what ends them).
The nodes only turn messages into calls of :class:`BridgeRun` and samples into messages.

Lifecycle:

* **enable / estop.** The run starts at the first ``enable = true`` (cycle 0). A latched
  estop may still be on its way (transient-local samples arrive in any order): an enable is
  held until the estop state is known, or ``ENABLE_ESTOP_WAIT_S`` passed without an estop
  publisher, at most ``ENABLE_HOLD_MAX_S``. ``estop = true`` latches torque off in the
  supervisor and the cycle switches the actuators off at once (:meth:`BridgeCycle.torque_off`).
* **lockstep.** Cycle k+1 starts once every joint's command for t_k arrived; waiting longer
  than ``lockstep_timeout_s`` stops the run with an error (exit code 3, torque off).
* **real time.** A timer calls :meth:`BridgeRun.on_timer` at the control rate; cycle 0 is the
  first timer tick after the enable, and its time is the grid's origin. A tick source that can
  fire on the grid (:attr:`BridgeRun.tick_source`, the process' cycle timer,
  :mod:`mrm_common.ros.cycle_timer`) is aligned to it; the tick due is then the last grid point
  passed on the monotonic clock it fires by (a wake-up up to a period late serves its own tick).
  Otherwise (an rclpy timer at its own phase) it is the nearest grid point to the wall clock
  (robust to that phase). Ticks the bridge itself missed: on
  hardware (CAN) time went on, so they are stepped unpublished (counted as ``missed_cycles``);
  an emulator (:attr:`BridgeCycle.slips`) *slips* instead: nothing is integrated for them, the
  next sample is stamped at the tick due (counted as ``slipped_cycles``; the emulated time falls
  behind the wall clock, ``real_time_factor`` < 1), as a simulator under load runs slower than real
  time. The emulated robot and human never move without their controllers because the machine
  emulating them stalled — that would be a stall of the emulation, not of the control.
* **wait (emulators).** An emulator whose controllers have not answered its newest sample when the
  next tick is due waits for them up to ``command_wait_s`` (:mod:`mrm_common.command_wait`): its
  time slips instead of the command being held (counted: ``waited_cycles``; on hardware each would
  have been a held command). Only joints still answering are waited for.
* **hold.** A command late for its cycle is held by the supervisor for up to
  ``command_lifetime_s`` (counted: ``held_cycles``); past the lifetime the joint is damped until a
  fresh command comes (``expired_cycles``); a joint without one for ``watchdog_s`` is latched in
  damping until the next enable and reported stale (:mod:`mrm_common.safety`).
* **finish.** After the scenario's cycles the run is complete; with ``exit_when_done`` the
  node stops (exit code 0).
* **wake-up latency.** From the start of a real-time run to its end the run holds a PM QoS request
  for the CPUs' wake-up latency (``cpu_latency_us``, :mod:`mrm_common.cpu_latency`): an idle CPU must
  not sleep so deep that the next tick wakes late. Refused (no permission): logged, the run goes on.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from mrm_common import bridge_figures
from mrm_common.bridge_cycle import BridgeCycle
from mrm_common.command_wait import CommandWait
from mrm_common.cpu_latency import DEVICE as CPU_LATENCY_DEVICE
from mrm_common.cpu_latency import CpuLatencyRequest
from mrm_common.errors import SafetyError
from mrm_common.run_timing import LatencyStats, TickMonitor
from mrm_common.safety import DEFAULT_COMMAND_LIFETIME_S, DEFAULT_WATCHDOG_S
from mrm_common.schema import Field
from mrm_common.signals import EffortCommand

ENABLE_ESTOP_WAIT_S = 0.2
"""An enable waits this long for the estop state when no estop publisher is known [s]."""
ENABLE_HOLD_MAX_S = 1.0
"""An enable is held at most this long for the estop state [s]."""

RUN_FIELDS: dict[str, Field] = {
    "lockstep_timeout_s": Field("float", default=10.0, low=0.01, high=3600.0,
                                doc="lockstep: longest wait for a cycle's commands before the run stops [s]",
                                runtime=True),
    "command_lifetime_s": Field("float", default=DEFAULT_COMMAND_LIFETIME_S, low=0.0, high=1.0,
                                doc="a command late for its cycle is held this long at most, then the joint is "
                                    "damped until a fresh command comes [s] (default: half the module-side "
                                    "command timeout; 0 = no hold)"),
    "watchdog_s": Field("float", default=DEFAULT_WATCHDOG_S, low=0.0, high=60.0,
                        doc="a joint without a fresh command this long is latched in damping until the next "
                            "enable and reported stale [s, >= command_lifetime_s] (default: EtherCAT's 100 ms "
                            "process-data watchdog)"),
    "watchdog_arm_s": Field("float", default=0.5, low=0.0, high=60.0,
                            doc="time a joint delivers commands after enable before the watchdog may latch it "
                                "[s] (start-up transient: damping, not latched)"),
    "cpu_latency_us": Field("int", default=0, low=-1, high=100000,
                            doc="real time: hold this CPU wake-up latency bound [µs] on /dev/cpu_dma_latency while "
                                "the run lasts (PM QoS; 0 = idle CPUs poll, as cyclictest holds; -1 = no request)"),
    "exit_when_done": Field("bool", default=True, doc="stop the node after the scenario's duration", runtime=True),
    "stats_file": Field("str", default="", doc="write timing statistics (JSON) here at exit ('' = none)",
                        runtime=True),
}
"""The bridge parameters of the run lifecycle (both bridges declare them)."""


def arm_after_commands(watchdog_arm_s: float, rate_hz: float) -> int:
    """Commands per joint after an enable before the watchdog latches (``watchdog_arm_s`` at the rate)."""
    return max(1, int(round(watchdog_arm_s * rate_hz)))


@dataclass
class RunEnd:
    """Why the run stopped: exit code (0 complete, 3 error) and message."""

    code: int
    message: str


class TickSource(Protocol):
    """What calls :meth:`BridgeRun.on_timer` in real time (:class:`mrm_common.ros.cycle_timer.CycleTimer`)."""

    def align(self, origin_monotonic_ns: int) -> bool:
        """Fire on ``origin + k·period`` [ns, monotonic] from now on; False if it cannot (keeps its own phase)."""


class BridgeRun:
    """Drives a :class:`BridgeCycle` through a run (see module docstring).

    Args:
        cycle: the bridge's cycle.
        lockstep: lockstep (else real time).
        params: the :data:`RUN_FIELDS` values.
        on_end: called once when the run ends (node: stop with that exit code).
        log: ``log(level, text)`` with level ``info``/``warn``/``error``.
        wait_s: ``wait_s(lockstep)`` how long a cycle may wait for its sample [s] (CAN feedback; sim 0).
        clock_ns: the node's clock [ns] (real time: the grid origin, the stamps).
        monotonic: wall clock [s] for timeouts.
        monotonic_ns: the clock the ticks run on when the tick source is aligned [ns] (the node's clock is
            the system time, which NTP may slew by up to 500 ppm: 15 ms over a 30 s run).
        command_wait_s: real time, an emulator (``cycle.slips``): the longest wait for the answers to
            the newest sample at a due tick [s] (0 = hold at once, as hardware; ignored otherwise).
        cpu_latency_device: the PM QoS device of the ``cpu_latency_us`` request (a test passes a file).
    """

    def __init__(self, cycle: BridgeCycle, lockstep: bool, params: dict, on_end: Callable[[RunEnd], None],
                 log: Callable[[str, str], None], wait_s: Callable[[], float] = lambda: 0.0,
                 clock_ns: Callable[[], int] = time.monotonic_ns,
                 monotonic: Callable[[], float] = time.monotonic, command_wait_s: float = 0.0,
                 cpu_latency_device: str = CPU_LATENCY_DEVICE,
                 monotonic_ns: Callable[[], int] = time.monotonic_ns) -> None:
        self.cycle = cycle
        self.sup = cycle.supervisor
        self.lockstep = bool(lockstep)
        self.p = params
        self.on_end, self.log, self.wait_s = on_end, log, wait_s
        self.clock_ns, self.monotonic = clock_ns, monotonic
        self.monotonic_ns = monotonic_ns
        self.tick_source: TickSource | None = None
        """Real time: what calls :meth:`on_timer` (a :class:`~mrm_common.ros.cycle_timer.CycleTimer`), told the
        grid at the start (``align(monotonic_ns)``): it then fires on the ticks, a whole period of margin."""
        self._grid: tuple[int, int] | None = None
        """With an aligned tick source: (the monotonic time, the origin) at the start; the tick due is counted on
        the monotonic clock the ticks fire by (the stamps stay origin + k·T)."""
        self.T = cycle.period_ns
        self.started = self.done = False
        self.start_pending = False
        self.pending_enable: float | None = None
        self.estop_heard = False
        self.estop_wall: float | None = None
        self.estop_reaction_wall_s: float | None = None
        self.end: RunEnd | None = None
        self.wait_since = monotonic()
        self.t_start: float | None = None
        self.t_done: float | None = None
        """Wall time [s] the last cycle was published (the run's figures end there, not at the node's close)."""
        self.latency = LatencyStats(self.sup.limits.n)
        self.ticks = TickMonitor()
        self.published = 0
        cfg = self.sup.config
        self.published_stamps: deque[int] = deque(maxlen=max(cfg.lifetime_periods, cfg.watchdog_periods) + 8)
        self.stale_published: dict[int, int] = {}
        """Per joint whose command went stale: published cycles after its last command at detection."""
        self.command_wait = CommandWait(command_wait_s if cycle.slips and not self.lockstep else 0.0)
        self._unheard_given_up: set[int] = set()
        """Joints never heard from that a wait already timed out for (not waited for again)."""
        self.cpu_latency = CpuLatencyRequest(-1 if self.lockstep else int(params["cpu_latency_us"]),
                                             cpu_latency_device)

    # ---------------------------------------------------------------- operator
    def on_enable(self, value: bool, estop_publishers: int) -> None:
        """``enable`` received; ``estop_publishers``: how many publish ``estop`` (0 = none known)."""
        if value and not self.estop_heard:
            self.pending_enable = self.monotonic()
            self.poll_enable(estop_publishers)
            return
        self._apply_enable(bool(value))

    def poll_enable(self, estop_publishers: int) -> None:
        """Apply a held enable once the estop state is known, or no estop publisher shows up."""
        if self.pending_enable is None:
            return
        waited = self.monotonic() - self.pending_enable
        if self.estop_heard or (estop_publishers == 0 and waited > ENABLE_ESTOP_WAIT_S) or waited > ENABLE_HOLD_MAX_S:
            self._apply_enable(True)

    def _apply_enable(self, value: bool) -> None:
        self.pending_enable = None
        refusal = self.cycle.enable_refusal() if value else None
        if refusal is not None:
            self.log("error", f"enable refused: {refusal}")
            return
        try:
            self.sup.set_enable(value, self.tick_ref_ns())
        except SafetyError as exc:
            self.log("error", str(exc))
            return
        if value:
            self.stale_published.clear()
        self.cycle.enabled(value)
        self.log("info", f"enable = {value} → {self.sup.state}")
        if value and not self.started:
            if self.lockstep:
                self._start()
            else:
                self.start_pending = True  # cycle 0 = the next timer tick

    def on_estop(self, value: bool) -> None:
        """``estop`` received: latched torque off (the actuators at once), or the latch cleared."""
        self.estop_heard = True
        was = self.sup.estop_latched
        self.sup.set_estop(bool(value), self.tick_ref_ns())
        if value:
            self.cycle.torque_off()
            if not was:
                self.estop_wall, self.estop_reaction_wall_s = self.monotonic(), None
            self.log("error", f"estop = true → {self.sup.state} (torque off)")
        elif was:
            self.log("warn", f"estop = false → {self.sup.state} (enable needed)")
        self.poll_enable(1)

    # ---------------------------------------------------------------- commands
    def tick_ref_ns(self) -> int:
        """Stamp of the newest published cycle (commands and operator events are judged against it)."""
        return self.cycle_stamp(max(self.cycle.cycle, 0)) if self.started else 0

    def cycle_stamp(self, k: int) -> int:
        return self.cycle.origin_ns + k * self.T

    def on_command(self, cmd: EffortCommand, received_ns: int | None = None) -> str | None:
        """A player's decoded command: None if accepted (lockstep: may step), else why not."""
        if not self.started:
            return "not_started"
        reason = self.cycle.offer_command(cmd)
        if reason is not None:
            return reason
        t = time.perf_counter_ns() if received_ns is None else received_ns
        # cycles are keyed by stamp: after an emulator's slip, cycle k is no longer origin + k·T
        now = self.cycle_stamp(self.cycle.cycle)
        if self.latency.command(cmd.stamp_ns, cmd.joint_index, t) and cmd.stamp_ns == now:
            if self.lockstep:
                self._step_lockstep()
            else:
                self.cycle.commands_ready()
                if self.command_wait.waiting:
                    self._on_timer()  # the tick waited for these answers: step now (not a timer tick)
        return None

    # ---------------------------------------------------------------- cycles
    def _start(self) -> None:
        if self.cpu_latency.wanted:
            if self.cpu_latency.hold():
                self.log("info", f"CPU wake-up latency held at {self.cpu_latency.target_us} µs for the run (PM QoS)")
            else:
                self.log("warn", f"CPU wake-up latency not held ({self.cpu_latency.refusal}): on an idle machine, "
                                 "above all a virtual one, ticks may wake late (cpu_latency_us; docs/graph.md)")
        self.started = True
        self.ticks.armed = True
        origin = 0 if self.lockstep else self.clock_ns()
        self._grid = None
        if not self.lockstep and self.tick_source is not None:
            mono = self.monotonic_ns()
            if self.tick_source.align(mono):
                # fired on the grid: a wake-up ε late is due tick ⌊ε/T⌋, a whole period of margin (with the nearest
                # grid point and a timer at a phase φ after the grid, ½ − φ: a late wake-up counted a tick too many)
                self._grid = (mono, origin)
        self.cycle.begin(origin, self.wait_s())
        self._published()
        self.t_start = self.monotonic()

    def _stepped(self) -> None:
        """After every step: note joints that just went stale (published cycles they left unanswered)."""
        for j in self.sup.stale_at_ns:
            if j not in self.stale_published:
                last = self.sup.last_command_stamp(j) or 0
                self.stale_published[j] = sum(1 for t in self.published_stamps if t > last)

    def _published(self) -> None:
        self.published += 1
        self.published_stamps.append(self.cycle_stamp(self.cycle.cycle))
        self.latency.published(self.cycle_stamp(self.cycle.cycle), time.perf_counter_ns())
        self.wait_since = self.monotonic()
        if self.estop_wall is not None and self.estop_reaction_wall_s is None and self.sup.torque_off_at_ns is not None:
            self.estop_reaction_wall_s = self.monotonic() - self.estop_wall

    def finished(self) -> bool:
        """True once the last cycle was published (the run is complete; stops the node if asked)."""
        if self.cycle.cycle + 1 >= self.cycle.n_cycles:
            if not self.done:
                self.done = True
                self.t_done = self.monotonic()
                self.cycle.close()
                self.cpu_latency.release()
                self.log("info", bridge_figures.completion_line(self))
                if self.p["exit_when_done"]:
                    self._end(RunEnd(0, ""))
            return True
        return False

    def _step_lockstep(self) -> None:
        if self.finished():
            return
        self.cycle.step(True, self.wait_s())
        self._stepped()
        self._published()

    def on_timer(self) -> None:
        """Real time: the control-rate timer fired."""
        t_in = self.ticks.enter()
        try:
            self._on_timer()
        finally:
            if self.started:
                self.ticks.exit(t_in, self.cycle.cycle)

    def _on_timer(self) -> None:
        if self.start_pending:
            self.start_pending = False
            self._start()
            return
        if not self.started or self.done or self.end is not None:
            return
        origin = self.cycle.origin_ns
        # the tick due: with a tick source on the grid (aligned at the start) the last grid point passed on its
        # clock — a wake-up up to a period late still serves its own tick (an emulator's slips move the origin);
        # otherwise the nearest grid point on the node's clock (robust to the timer's phase)
        if self._grid is not None:
            mono0, origin0 = self._grid
            due = (self.monotonic_ns() - mono0 - (origin - origin0)) // self.T
        else:
            due = (self.clock_ns() - origin + self.T // 2) // self.T
        if due <= self.cycle.cycle:
            return
        if self.command_wait.enabled:
            awaited, timeouts = self._awaited(), self.command_wait.timeouts
            if self.command_wait.hold_tick(self.monotonic(), awaited):
                return  # an emulator waits for its answering controllers (its time slips meanwhile)
            if self.command_wait.timeouts > timeouts:  # not coming: a joint never heard from is not waited for again
                self._unheard_given_up.update(j for j in awaited if self.sup.last_command_stamp(j) is None)
        late = due - 1 - self.cycle.cycle
        if late > 0 and self.cycle.slips:
            self.cycle.slip(late)  # an emulator late for its own ticks: the emulated time slips
            self.ticks.slipped(self.cycle.cycle, late)
        while self.cycle.cycle < due - 1 and not self.cycle.slips and not self.finished():
            self.cycle.step(False, 0.0)  # a tick the bridge missed: stepped, nothing published
            self._stepped()
            self.ticks.missed(self.cycle.cycle)
        if not self.finished():
            self.cycle.step(True, self.wait_s())
            self._stepped()
            self._published()

    def _awaited(self) -> list[int]:
        """Joints without a command for the newest sample that are still answering (their newest
        command within the lifetime), or not heard from yet (the controllers are up before the enable;
        once a wait for one times out it is not waited for again): the ones an emulator waits for.
        Without the start-up wait the first samples went out before the first answers, and a player
        waiting for this tick's intention (docs/algorithm.md D11) was released by the next sample."""
        stamp = self.cycle_stamp(self.cycle.cycle)
        oldest = self.sup.oldest_within_lifetime(stamp)
        out = []
        for j in self.latency.missing(stamp):
            last = self.sup.last_command_stamp(j)
            if (last is None and j not in self._unheard_given_up) or (last is not None and last >= oldest):
                out.append(j)
        return out

    def check_timeout(self, missing: Callable[[], list[int]] | None = None) -> None:
        """Lockstep: stop the run with an error when a cycle's commands are overdue."""
        if not self.lockstep or not self.started or self.done or self.end is not None:
            return
        waited = self.monotonic() - self.wait_since
        if waited > self.p["lockstep_timeout_s"]:
            late = self.latency.missing(self.cycle_stamp(self.cycle.cycle))
            self.stop_with_error(f"lockstep timeout: no command for cycle {self.cycle.cycle} from "
                                 f"{', '.join(f'joint_{j}' for j in late)} after {waited:.2f} s")

    def waited_s(self) -> float:
        """Wall time since the newest sample went out [s]."""
        return self.monotonic() - self.wait_since

    def stop_with_error(self, why: str) -> None:
        """Torque off and end the run with exit code 3."""
        self.sup.set_estop(True, self.tick_ref_ns())
        self.cycle.torque_off()
        self._end(RunEnd(3, why + "; torque off, stopping the run"))

    def _end(self, end: RunEnd) -> None:
        self.cpu_latency.release()
        if self.end is None:
            self.end = end
            self.on_end(end)

    def close(self) -> None:
        """The node closes: drop what the run holds (the wake-up latency request)."""
        self.cpu_latency.release()

    # ---------------------------------------------------------------- figures
    @property
    def missed(self) -> int:
        return self.ticks.missed_count

    def values(self) -> dict[str, str]:
        """Key values for /diagnostics (:func:`mrm_common.bridge_figures.run_values`)."""
        return bridge_figures.run_values(self)

    def real_time_factor(self) -> float | None:
        """Emulated seconds per wall second since the start (:func:`mrm_common.bridge_figures.real_time_factor`)."""
        return bridge_figures.real_time_factor(self)

    def stats(self) -> dict:
        """Run statistics, the bridge's ``stats_file`` (:func:`mrm_common.bridge_figures.run_stats`)."""
        return bridge_figures.run_stats(self)
