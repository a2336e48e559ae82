"""CanBridgeCore: the can_bridge without ROS and without a bus object.

One cycle k (period T, stamp t_k = origin + k·T), driven by the node (or a test):

1. :meth:`begin_cycle` returns the SYNC for k (the previous cycle's missing
   feedback is counted lost first).
2. :meth:`on_frame` for every received frame: feedback whose counter is
   ``k mod 16`` belongs to this cycle (an older one is *late* and ignored);
   heartbeats and error reports update the module states.
3. :meth:`sample` (when :meth:`sample_complete`, or at the node's deadline) gives
   the JointStateSample and WrenchSample stamped t_k (missing values held).
4. :meth:`offer_command` per player command; :meth:`command_frames` runs the
   :class:`~mrm_common.safety.SafetySupervisor` and encodes one command frame per
   module, so no frame outside the limits ever reaches the bus.

A module that resets (BOOT), reports FAULT, drops out of ENABLED by itself,
loses its feedback for ``feedback_loss_cycles`` cycles or sat on a bus-off is
*latched*: its frames say Enable = 0 / Mode OFF until an explicit enable.

The frames are the business of a :class:`~mrm_hw_bridge.protocol.backend.BridgeProtocol`
(``mrm`` by default, ``cia402``): the core sees protocol-neutral values only. A backend's
watchdog (CANopen heartbeat consumer) or a frame that asks for it (CANopen EMCY) puts the
bridge in the *safe state*: that module latched and the supervisor disabled (every joint
torque off) until an explicit enable.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import can
import numpy as np

from mrm_common.errors import ConfigError, SafetyError
from mrm_common.safety import ENABLED, MODE_OFF, SafetyOutput, SafetySupervisor
from mrm_common.signals import EffortCommand, JointStateSample, WrenchSample
from mrm_hw_bridge.bridge.diagnostics import BridgeDiagnostics, bridge_diagnostics
from mrm_hw_bridge.bridge.modules import ModuleView
from mrm_hw_bridge.protocol.backend import BridgeProtocol
from mrm_hw_bridge.protocol.busload import FrameBitsSampler
from mrm_hw_bridge.protocol.codec import Decoded, ModuleCodec
from mrm_hw_bridge.protocol.dbc import COUNTER_MODULO, ErrorCode, Mode, ModuleState

if TYPE_CHECKING:
    from mrm_control.wrench_source import WrenchSource  # set by make_bridge (estimated force); Pinocchio

OK, WARN, ERROR = 0, 1, 2
CAN_ERR_BUSOFF = 0x40
"""Error class bit of an error frame's id (SocketCAN ``CAN_ERR_BUSOFF``; the emulator uses it too)."""


@dataclass
class BridgeConfig:
    """can_bridge settings.

    Attributes:
        module_ids: node ids in joint order (``joint_1`` first).
        force_id: node id of the handle force sensor, or None (then the wrench is not measured).
        period_ns: control period T [ns].
        bitrate: nominal bus bitrate [bit/s] (for the bus load).
        feedback_loss_cycles: consecutive cycles without feedback before a module counts as lost.
        load_window_s: bus-load averaging window [s].
    """

    module_ids: list[int]
    force_id: int | None
    period_ns: int
    bitrate: int = 1_000_000
    feedback_loss_cycles: int = 10
    load_window_s: float = 1.0

    def __post_init__(self) -> None:
        if self.period_ns <= 0:
            raise ConfigError("rate_hz", f"period must be > 0 ns, got {self.period_ns}")
        if not 10_000 <= self.bitrate <= 1_000_000:
            raise ConfigError("bitrate", f"classic CAN bitrate must be 10 kbit/s .. 1 Mbit/s, got {self.bitrate}")
        if self.feedback_loss_cycles < 1:
            raise ConfigError("feedback_loss_cycles", f"must be >= 1, got {self.feedback_loss_cycles}")


class CanBridgeCore:
    """Frames ↔ samples and commands for one bus (see module docstring)."""

    def __init__(self, config: BridgeConfig, supervisor: SafetySupervisor, codec: BridgeProtocol | None = None,
                 origin_ns: int = 0, clock: Callable[[], float] | None = None) -> None:
        self.config = config
        self.supervisor = supervisor
        if supervisor.limits.n != len(config.module_ids):
            raise ConfigError("module_ids", f"{len(config.module_ids)} node ids for {supervisor.limits.n} joints")
        self.codec: BridgeProtocol = codec or ModuleCodec(config.module_ids, config.force_id,
                                                          accept=("feedback", "force", "heartbeat", "error"))
        self.modules = [ModuleView(node, i + 1) for i, node in enumerate(config.module_ids)]
        self._by_node = {m.node: m for m in self.modules}
        self.n = len(self.modules)
        self.origin_ns = int(origin_ns)
        supervisor.set_origin(self.origin_ns)
        self.clock = clock or (lambda: self.stamp() * 1e-9)
        """Time base [s] of frame timestamps and the bus load (default: the cycle stamps)."""
        self.cycle = -1
        self.force = np.full(3, np.nan)
        self.force_fresh_cycle: int | None = None
        self.force_state: ModuleState | None = None
        self.counters: Counter = Counter()
        self.bus_off = False
        self.bus_off_events = 0
        self._cmd_counter = {m.node: 0 for m in self.modules}
        """Rolling counter of each module's command stream (+1 per frame to that module)."""
        self._commanded: set[int] = set()
        self._bits: deque[tuple[float, float]] = deque()
        self._frame_bits = FrameBitsSampler()   # the live load figure: exact on a sample (busload.py)
        self._first_s: float | None = None
        self._bus_state_error = False
        self.sampled_cycle: int | None = None
        """Cycle whose sample went out: later feedback of that cycle is late (held, not fresh)."""
        self._synced_cycle: int | None = None
        self.error_log: deque[tuple[int, int, str]] = deque(maxlen=20)
        self.last_output: SafetyOutput | None = None
        self.wrench_source: WrenchSource | None = None
        """Optional ``mrm_control.wrench_source.WrenchSource``: with one, ``sample`` publishes its wrench (f̂)."""
        self.applied_effort: np.ndarray | None = np.zeros(len(self.modules))
        """With a wrench source: the output torques [N·m] the modules apply until the next SYNC, as the last
        command frames carry them (:meth:`BridgeProtocol.applied_torque`; zero before the first command, None
        when the protocol cannot tell): the observer's τ_s jump correction (docs/algorithm.md E9)."""

    # ------------------------------------------------------------------ time
    def stamp(self, k: int | None = None) -> int:
        """t_k [ns]."""
        return self.origin_ns + (self.cycle if k is None else k) * self.config.period_ns

    def _account(self, msg: can.Message, now_s: float) -> None:
        if self._first_s is None:
            self._first_s = now_s
        if not msg.is_error_frame:
            self._bits.append((now_s, self._frame_bits.bits(msg)))
        while self._bits and self._bits[0][0] < now_s - self.config.load_window_s:
            self._bits.popleft()

    def bus_load(self, now_s: float) -> float:
        """Fraction of the bus used over the last ``load_window_s`` (frames seen and sent)."""
        if self._first_s is None:
            return 0.0
        span = min(self.config.load_window_s, now_s - self._first_s)
        return sum(b for _, b in self._bits) / (span * self.config.bitrate) if span > 0 else 0.0

    # ------------------------------------------------------------------ cycle
    def begin_cycle(self) -> can.Message:
        """Close cycle k−1 and return the SYNC frame that starts cycle k."""
        if self.cycle >= 0 and self._synced_cycle == self.cycle:
            for m in self.modules:
                if m.fresh_cycle != self.cycle:
                    m.missing_cycles += 1
                    m.counters["missing"] += 1
                    self.counters["lost_feedback"] += 1
                    if m.missing_cycles >= self.config.feedback_loss_cycles:
                        m.latch("lost", self.cycle)
            if self.config.force_id is not None and self.force_fresh_cycle != self.cycle:
                self.counters["lost_force"] += 1
        self.cycle += 1
        self._synced_cycle = self.cycle
        self._commanded.clear()
        now = self.clock()
        for node, reason in self.codec.watch(now):
            self.safe_stop(node, reason)
        msg = self.codec.sync(self.cycle, now)
        self._account(msg, now)
        return msg

    def skip_cycle(self) -> None:
        """A cycle the bridge missed (its timer was late): no SYNC, no feedback expected, nothing sampled.

        The cycle counter moves on, so the stamps keep wall time; the modules step their plant for
        the period when the next SYNC arrives. Counted as ``skipped_cycles``.
        """
        self.cycle += 1
        self.sampled_cycle = self.cycle
        self._commanded.clear()
        self.counters["skipped_cycles"] += 1

    def on_frame(self, msg: can.Message, now_s: float | None = None) -> Decoded | None:
        """Handle one received frame (any kind); returns the decoded frame or None if rejected."""
        now_s = self.clock() if now_s is None else now_s
        if msg.is_error_frame:
            self.counters["error_frames"] += 1
            if msg.arbitration_id & CAN_ERR_BUSOFF:
                self.set_bus_off(True)
        else:
            self._account(msg, now_s)
        dec = self.codec.decode(msg, now_s)
        if dec is None:
            return None
        late_in_cycle = False
        if dec.kind in ("feedback", "force"):
            if dec.values["Counter"] != self.cycle % COUNTER_MODULO or self.sampled_cycle == self.cycle:
                self.counters[f"late_{dec.kind}"] += 1
                if dec.kind == "feedback":
                    self._by_node[dec.node].counters["late"] += 1
                if dec.values["Counter"] != self.cycle % COUNTER_MODULO:
                    return dec
                late_in_cycle = True  # this cycle's, but after its sample went out: newest value, not fresh
        if dec.node == self.config.force_id:
            if "State" in dec.values:
                self.force_state = ModuleState(int(dec.values["State"]))
            if dec.kind == "force":
                self.force = np.array([dec.values["ForceX"], dec.values["ForceY"], dec.values["ForceZ"]])
                if not late_in_cycle:
                    self.force_fresh_cycle = self.cycle
            if dec.kind == "heartbeat" and self.force_state == ModuleState.BOOT:
                self.codec.reset_node(dec.node)
            return dec
        if self.bus_off and dec.kind == "feedback" and not self._bus_state_error:
            self.set_bus_off(False)  # frames flow again: the bus recovered (modules stay latched)
        m = self._by_node[dec.node]
        state = ModuleState(int(dec.values["State"]))
        if state == ModuleState.BOOT and m.state not in (None, ModuleState.BOOT):
            self.codec.reset_node(m.node)  # a rebooted module restarts its counters
        m.report(state, self.cycle)
        if dec.kind == "feedback":
            m.position, m.velocity, m.effort = dec.values["Position"], dec.values["Velocity"], dec.values["JointTorque"]
            m.counters["feedback"] += 1
            if not late_in_cycle:
                m.fresh_cycle, m.missing_cycles = self.cycle, 0
        elif dec.kind == "error":
            m.last_error = ErrorCode(int(dec.values["ErrorCode"])) if int(dec.values["ErrorCode"]) in \
                ErrorCode._value2member_map_ else ErrorCode.NONE
            m.counters["errors"] += 1
            self.error_log.append((self.cycle, m.node, m.last_error.name))
            if dec.values.get("SafeStop"):
                self.safe_stop(m.node, "emcy")
        if m.fault_reset_pending and m.state in (ModuleState.READY, ModuleState.ENABLED):
            m.fault_reset_pending = False
        return dec

    def sample_complete(self) -> bool:
        """Every module's (and the force sensor's) feedback for this cycle is in."""
        done = all(m.fresh_cycle == self.cycle for m in self.modules)
        return done and (self.config.force_id is None or self.force_fresh_cycle == self.cycle)

    def sample(self) -> tuple[JointStateSample, WrenchSample]:
        """The cycle's joint state and wrench, stamped t_k (missing values are the last ones held)."""
        t = self.stamp()
        self.sampled_cycle = self.cycle
        js = JointStateSample(t, np.array([m.position for m in self.modules]),
                              np.array([m.velocity for m in self.modules]),
                              np.array([m.effort for m in self.modules]))
        wr = WrenchSample(t, self.force.copy(), False)
        if self.wrench_source is not None:
            # the frames of the previous cycle went out before this cycle's SYNC: the modules applied them over
            # [t_{k-1}, t_k) (lockstep: exactly; real time: from their reception, a fraction of T after t_{k-1})
            wr = self.wrench_source.update(js, wr, self.applied_effort)
            self.supervisor.observe_force(wr.force)
        elif self.config.force_id is not None:
            self.supervisor.observe_force(self.force)
        return js, wr

    # ------------------------------------------------------------------ commands
    def offer_command(self, cmd: EffortCommand) -> str | None:
        """A player's command; None if accepted, else the reason it was dropped (counted by the supervisor)."""
        reason = self.supervisor.offer_command(cmd.joint_index, cmd.effort, cmd.stamp_ns, self.stamp())
        if reason is None and cmd.stamp_ns == self.stamp():
            self._commanded.add(cmd.joint_index)
        return reason

    @property
    def commanded(self) -> set[int]:
        """Joints (1-based) whose command stamped t_k arrived."""
        return set(self._commanded)

    def commands_complete(self) -> bool:
        """Every joint's command stamped t_k arrived (lockstep)."""
        return len(self._commanded) == self.n

    def command_frames(self) -> list[can.Message]:
        """The supervisor's decision for this cycle, one command frame per module."""
        q = np.array([m.position for m in self.modules])
        dq = np.array([m.velocity for m in self.modules])
        out = self.supervisor.output(self.stamp(), q, dq)
        self.last_output = out
        frames = []
        now_s = self.clock()
        for i, m in enumerate(self.modules):
            tau = float(out.effort[i])
            if m.fault_reset_pending and not self.bus_off:
                enable, mode, tau = False, Mode.FAULT_RESET, 0.0
            elif m.latched or out.modes[i] == MODE_OFF or self.bus_off or not math.isfinite(tau):
                enable, mode, tau = False, Mode.OFF, 0.0
            else:
                enable, mode = True, Mode.TORQUE
            m.sent_enable = enable
            msg = self.codec.command(m.node, tau, enable, mode, self._next_counter(m.node), self.cycle, now_s)
            self._account(msg, now_s)
            frames.append(msg)
        if self.wrench_source is not None:
            self._note_applied(frames)
        return frames

    def _note_applied(self, frames: list[can.Message]) -> None:
        applied = [self.codec.applied_torque(m.node, f) for m, f in zip(self.modules, frames)]
        self.applied_effort = None if any(a is None for a in applied) else np.array(applied, dtype=float)

    def _next_counter(self, node: int) -> int:
        self._cmd_counter[node] = (self._cmd_counter[node] + 1) % COUNTER_MODULO
        return self._cmd_counter[node]

    def off_frames(self) -> list[can.Message]:
        """Torque-off frames for every module now (estop path: not waiting for the cycle)."""
        frames = []
        for m in self.modules:
            m.sent_enable = False
            msg = self.codec.stop_command(m.node, self._next_counter(m.node), max(self.cycle, 0), self.clock())
            self._account(msg, msg.timestamp)
            frames.append(msg)
        if self.wrench_source is not None:
            self.applied_effort = np.zeros(len(self.modules))  # off from now on (mid-period: that jump is not corrected)
        return frames

    # ------------------------------------------------------------------ operator and bus
    def set_estop(self, stop: bool) -> None:
        """estop (latched in the supervisor); the node should send :meth:`off_frames` at once."""
        self.supervisor.set_estop(stop, self.stamp())

    def set_enable(self, enable: bool) -> None:
        """Explicit enable: clears the module latches (FAULT modules get a FAULT_RESET first).

        Raises:
            SafetyError: estop latched, or the bus is off.
        """
        if enable and self.enable_refusal():
            raise SafetyError(f"enable refused: {self.enable_refusal()}")
        self.supervisor.set_enable(enable, self.stamp())
        if enable:
            self.clear_latches()

    def enable_refusal(self) -> str | None:
        """Why an enable must be refused now, or None."""
        return "the CAN bus is off" if self.bus_off else None

    def clear_latches(self) -> None:
        """After an accepted enable: the module latches clear (FAULT modules get a FAULT_RESET first;
        modules that were reset, lost or silent restart their protocol session)."""
        self.codec.restart([m.node for m in self.modules if m.latch_reason in ("reset", "lost", "heartbeat")])
        for m in self.modules:
            m.latched, m.latch_reason, m.latched_at_cycle = False, "", None
            m.missing_cycles = 0
            m.fault_reset_pending = m.state == ModuleState.FAULT

    def safe_stop(self, node: int, reason: str) -> None:
        """A module's life sign is gone or it reported an emergency: latch it, disable the supervisor."""
        m = self._by_node.get(node)
        if m is not None:
            m.latch(reason, self.cycle)
        self.counters[f"safe_stop_{reason}"] += 1
        if self.supervisor.state == ENABLED:
            self.supervisor.set_enable(False, self.stamp())

    def note_bus_state(self, error: bool) -> None:
        """The controller's state (python-can ``BusState.ERROR`` = bus-off) as polled by the node."""
        self._bus_state_error = error
        if error:
            self.set_bus_off(True)

    def set_bus_off(self, off: bool) -> None:
        """The controller reported bus-off (or recovered): safe state, every module latched, ERROR."""
        if off and not self.bus_off:
            self.bus_off_events += 1
            for m in self.modules:
                m.latch("bus_off", self.cycle)
            if self.supervisor.state == ENABLED:
                self.supervisor.set_enable(False, self.stamp())
        self.bus_off = off

    # ------------------------------------------------------------------ diagnostics
    def diagnostics(self, now_s: float) -> BridgeDiagnostics:
        """Level, summary and key values: bus load, frame counters, module states (see ``bridge.diagnostics``)."""
        return bridge_diagnostics(self, now_s)
