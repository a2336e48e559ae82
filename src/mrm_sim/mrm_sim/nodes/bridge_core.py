"""The sim bridge's cycle, ROS-free: plant + human behind the safety supervisor.

Tick k (contract "The cycle"): the bridge publishes the sample of t_k; the players'
commands stamped t_k are then applied over [t_k, t_k+T). :meth:`SimBridgeCore.advance`
does that step and samples t_{k+1}: the supervisor chooses the torque for the period
starting at t_k from the newest commands (an older one than t_k's is held within the
command lifetime), the plant integrates it over the period, and the new sample is returned. In lockstep the node
calls ``advance`` once every command for t_k arrived, in real time once per timer tick. The
emulator *slips* (:meth:`SimBridgeCore.slip`) when it was itself late for ticks, unless
``catch_up``: the plant is not integrated for them, the next sample is stamped at the tick due.

The lifetime counts only published ticks: a tick the bridge itself missed (nothing was
published, no player could answer it) never shortens a command's life; ``lifetime_periods + 1``
published ticks without an answer make it expired (damped), ``watchdog_periods + 1`` stale (latched).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mrm_common.bridge_cycle import BridgeCycle
from mrm_common.safety import DEFAULT_COMMAND_LIFETIME_S, DEFAULT_WATCHDOG_S, SafetyOutput, supervisor_for
from mrm_common.scenario import Scenario
from mrm_common.signals import JointStateSample, WrenchSample
from mrm_control.wrench_source import make_wrench_source
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot
from mrm_sim.scenario_plant import make_plant


@dataclass
class BridgeSample:
    """What the bridge publishes for one tick."""

    k: int
    stamp_ns: int
    joint_state: JointStateSample
    wrench: WrenchSample
    z_hd: np.ndarray
    force_true: np.ndarray


class SimBridgeCore(BridgeCycle):
    """Plant, human and supervisor of one run (the sim bridge's :class:`~mrm_common.bridge_cycle.BridgeCycle`).

    ``sink(sample)`` publishes a sample (the node sets it; default: nothing).

    Args:
        scenario: the validated scenario.
        command_lifetime_s, damping, force_trip_cycles, arm_after_commands, watchdog_s: supervisor
            settings (damping None = module default).
        command_delay_periods: 0 = a cycle's command drives the period after its own sample; 1 = the
            period after the next (real time: the sample goes out at its tick, as hardware does).
        catch_up: real time, ticks the bridge itself missed: True = stepped unpublished (the plant
            keeps wall time, as hardware would); False (default) = the emulated time slips.
    """

    def __init__(self, scenario: Scenario, command_lifetime_s: float = DEFAULT_COMMAND_LIFETIME_S,
                 damping: float | None = None,
                 force_trip_cycles: int = 3, arm_after_commands: int = 20, command_delay_periods: int = 0,
                 watchdog_s: float = DEFAULT_WATCHDOG_S, catch_up: bool = False) -> None:
        self.scenario = scenario
        self.n_cycles = scenario.n_cycles
        self.robot = load_robot(scenario.robot_path)
        self.n = self.robot.n
        self.period_ns = int(round(1e9 / scenario.rate_hz))
        self.plant = make_plant(scenario)

        # the controllers' model (robot file): a plant.mismatch is a true-plant property the observer does not know
        self.wrench_source = make_wrench_source(scenario, self.robot, RobotModel(self.robot))
        """What goes out on ``wrench``: the sensor's reading, or f̂ (``human.force_source: estimated``)."""
        self.supervisor = supervisor_for(scenario, self.robot, self.period_ns, command_lifetime_s, damping,
                                         force_trip_cycles, arm_after_commands, watchdog_s)
        if command_delay_periods not in (0, 1):
            raise ValueError(f"command_delay_periods must be 0 or 1, got {command_delay_periods}")
        self.delay = command_delay_periods
        """1: the command answering sample k drives [t_k+1, t_k+2) (the plant integrates right after a
        publish, as hardware applies a command a period after its sample); 0: it drives [t_k, t_k+1)."""
        self._ahead: BridgeSample | None = None
        self.slips = not catch_up
        self.origin_ns = 0
        self.k = -1
        self.last: BridgeSample | None = None
        self.last_output: SafetyOutput | None = None
        self.sink = lambda sample: None

    # ---- BridgeCycle ---------------------------------------------------------
    @property
    def cycle(self) -> int:
        return self.k

    def begin(self, origin_ns: int, wait_s: float = 0.0) -> None:
        self.sink(self.start(origin_ns))
        self.mark_published(0)
        if self.delay:
            self._ahead = self._integrate(self.stamp(-1))

    def step(self, publish: bool, wait_s: float = 0.0) -> None:
        if self.delay and self._ahead is not None:
            # one period of delay: publish the state integrated at the previous tick at once, then
            # integrate the coming period with the newest command (it answered the previous sample)
            assert self.last is not None, "begin() first"
            answered = self.last.stamp_ns
            s = self.last = self._ahead
            self.k = s.k
        else:
            s = self.advance()
        if publish:
            self.sink(s)
        if self.delay:
            # before tick k counts as published: the command of sample k−1 applies over [t_k, t_k+1),
            # its own period, with the whole lifetime past it (as a command in time without the delay);
            # sample k−1 by the stamp it went out with (after a slip the grid's origin moved)
            self._ahead = self._integrate(answered)
        if publish:
            self.mark_published(s.k)

    def slip(self, periods: int) -> None:
        """The next sample is for the tick ``periods`` after the one due: the grid's origin moves by
        whole periods (commands stay on the grid); the sample integrated ahead is restamped."""
        self.origin_ns += int(periods) * self.period_ns
        s = self._ahead
        if s is not None:
            t = self.stamp(s.k)
            self._ahead = replace(s, stamp_ns=t, joint_state=replace(s.joint_state, stamp_ns=t),
                                  wrench=replace(s.wrench, stamp_ns=t))

    def offer_command(self, cmd) -> str | None:
        ref = self.stamp(max(self.k, 0))
        return self.supervisor.offer_command(cmd.joint_index, cmd.effort, cmd.stamp_ns, ref)

    def stamp(self, k: int) -> int:
        """t_k [ns]."""
        return self.origin_ns + k * self.period_ns

    def start(self, origin_ns: int) -> BridgeSample:
        """Tick 0 at ``origin_ns``: sample the initial state (the plant starts at its reset state)."""
        self.origin_ns = int(origin_ns)
        self.supervisor.set_origin(self.origin_ns)
        self.k = 0
        self.last = self._sample_at(0)
        return self.last

    def advance(self) -> BridgeSample:
        """Apply the supervised commands over [t_k, t_k+T), then sample t_{k+1}."""
        assert self.last is not None, "start() first"
        self._apply(self.last.stamp_ns)  # the commands answering sample k, by the stamp it went out with
        self.k += 1
        self.last = self._sample_at(self.k)
        return self.last

    def _integrate(self, command_cycle_ns: int) -> BridgeSample:
        """One period delay: [t_k, t_k+T) under the command of the cycle stamped ``command_cycle_ns``
        (t_k−1), then the sample of t_k+1 (published at the next tick; ``last`` stays sample k)."""
        self._apply(command_cycle_ns)
        return self._sample_at(self.k + 1)

    def _apply(self, command_cycle_ns: int) -> None:
        """The supervised torque of the command stamped ``command_cycle_ns``, integrated over one period
        from the state of ``last``."""
        assert self.last is not None, "start() first"
        js = self.last.joint_state
        self.supervisor.observe_force(self.last.wrench.force)
        out = self.supervisor.output(command_cycle_ns, js.position, js.velocity)
        self.last_output = out
        self.plant.step(out.effort)

    def mark_published(self, k: int) -> None:
        """Tick k's sample went out (the players can answer it; the lifetime counts published ticks)."""
        self.supervisor.note_published(self.stamp(k))

    def _sample_at(self, k: int) -> BridgeSample:
        """The sample of tick k: the plant's sensors now (its state is t_k's), stamped t_k."""
        t = self.stamp(k)
        js, wr = self.plant.measure(t)
        wr = self.wrench_source.update(js, wr, self.plant.truth.effort)   # the effort applied over the last period
        truth = self.plant.truth
        return BridgeSample(k, t, js, wr, np.asarray(truth.z_hd, dtype=float), np.asarray(truth.f, dtype=float))
