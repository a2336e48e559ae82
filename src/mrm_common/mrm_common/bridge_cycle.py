"""The contract of one bridge's cycle, ROS-free: what :class:`~mrm_common.bridge_run.BridgeRun` drives.

``sim_bridge`` implements it with the emulated plant (:class:`mrm_sim.nodes.bridge_core.SimBridgeCore`),
``can_bridge`` with the modules on a python-can bus (:class:`mrm_hw_bridge.bridge.can_cycle.CanCycle`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

from mrm_common.safety import SafetySupervisor
from mrm_common.signals import EffortCommand


class BridgeCycle(ABC):
    """One bridge's cycle (sim: plant + human; CAN: the bus). Publishing goes to the node's sink.

    Attributes:
        supervisor: the one safety supervisor of the bridge.
        period_ns: control period T [ns].
        n_cycles: cycles of the run.
        origin_ns: stamp of cycle 0 [ns] (set by :meth:`begin`).
    """

    supervisor: SafetySupervisor
    period_ns: int
    n_cycles: int
    origin_ns: int = 0
    slips: bool = False
    """True: an emulator, whose own late ticks slip its emulated time (:meth:`slip`); False: hardware,
    whose missed ticks are stepped unpublished (time went on for the robot)."""

    @property
    @abstractmethod
    def cycle(self) -> int:
        """The current cycle k (its sample is the newest; −1 before the start)."""

    @abstractmethod
    def begin(self, origin_ns: int, wait_s: float) -> None:
        """Cycle 0 at ``origin_ns``: sample (waiting at most ``wait_s`` for it) and publish it."""

    @abstractmethod
    def step(self, publish: bool, wait_s: float) -> None:
        """Apply cycle k's supervised commands, then sample k+1 and publish it (unless the tick was missed).

        A published cycle is noted in the supervisor (``note_published``): the command lifetime
        counts published cycles only."""

    def slip(self, periods: int) -> None:
        """Emulators (:attr:`slips`): the next sample is for the tick ``periods`` after the one due
        (the tick grid's origin moves by whole periods; nothing is integrated for them)."""
        raise NotImplementedError(f"{type(self).__name__} cannot slip (hardware: time goes on)")

    @abstractmethod
    def offer_command(self, cmd: EffortCommand) -> str | None:
        """A player's command: None if accepted, else the reason it was refused."""

    def enable_refusal(self) -> str | None:
        """Why an enable must be refused now (CAN: the bus is off), or None."""
        return None

    def enabled(self, value: bool) -> None:
        """The supervisor took ``enable = value`` (CAN: an enable clears the module latches)."""

    def commands_ready(self) -> None:
        """Every joint's command for the current cycle is in (real time: CAN sends its frames now)."""

    def torque_off(self) -> None:
        """Actuators off at once (estop, error stop)."""

    def close(self) -> None:
        """The run ended: last frames out (CAN: torque off)."""
