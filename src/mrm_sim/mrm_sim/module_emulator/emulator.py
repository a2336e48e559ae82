"""ModuleEmulator: n joint modules and the handle force sensor on one CAN bus, from the mrm_sim plant.

The emulated time base is the bridge's SYNC: the plant advances one control
period per cycle, with the torque each module applies. The period [t_k, t_k+T)
is stepped as soon as every module has its command for cycle k (so the next
SYNC is answered at once), else when SYNC k+1 arrives (a period whose SYNC was
lost is stepped then too). Each SYNC ``k`` then samples ``plant.measure(k·T)`` and answers
with one feedback frame per module and one force frame, the rolling counters
equal to ``k mod 16``. Physics is the same as sim_bridge's
(``mrm_sim.scenario_plant.make_plant(scenario)``); signals are quantised and clipped as
the DBC carries them. Commands are applied from when they arrive until the
next SYNC steps the plant. The module-side watchdogs (command timeout by wall
clock, command older than ``stale_cycles`` SYNCs) turn a module's torque off,
so a dead bridge never leaves the last torque applied. Fault injection:
:class:`~mrm_sim.module_emulator.faults.FaultConfig`.
"""

from __future__ import annotations

import heapq
import math
from collections import Counter
from typing import Any, Sequence

import can
import numpy as np

from mrm_common import can_scaling as cs
from mrm_common.errors import ParameterError
from mrm_sim.module_emulator.faults import FaultConfig, FaultInjector
from mrm_sim.module_emulator.module import EmulatedModule, ModuleEvent
from mrm_hw_bridge.protocol.backend import EmulatedProtocol
from mrm_hw_bridge.protocol.codec import ModuleCodec
from mrm_hw_bridge.protocol.dbc import COUNTER_MODULO, CYCLE_ECHO_MODULO, ErrorCode, ModuleState
from mrm_hw_bridge.protocol.emulated_mrm import MrmEmulated

MAX_CATCH_UP_CYCLES = 1000
"""A SYNC counter jump larger than this restarts the emulated time base instead of stepping."""


class ModuleEmulator:
    """Emulated modules (ROS-free, transport-free: frames in, frames out).

    Args:
        plant: an ``mrm_sim`` plant (``measure(stamp_ns)``, ``step(effort)``, ``truth``).
        module_ids: node ids in joint order.
        force_id: node id of the handle force sensor, or None.
        period_s: control period T [s] (one plant step per SYNC).
        rated_torque: per-module torque limit [N·m] (the firmware clips to it).
        command_timeout_s: module-side command timeout [s] (wall clock of ``now_s``).
        stale_cycles: commands this many SYNCs old are ignored; none for that long → torque off.
        heartbeat_period_s: heartbeat interval [s].
        faults: fault injection (default none).
        wall_timeout_s: the wall-clock part of the watchdog if it should differ from
            ``command_timeout_s`` (lockstep: wall time between cycles is not the plant's time).
        protocol: the modules' end of the module protocol (default ``mrm``; ``protocol.backend``).
            The handle force sensor always speaks the mrm ``ForceSensor`` frame.
    """

    def __init__(self, plant: Any, module_ids: Sequence[int], force_id: int | None, period_s: float,
                 rated_torque: Sequence[float], command_timeout_s: float = 0.02, stale_cycles: int = 2,
                 heartbeat_period_s: float = 0.1, faults: FaultConfig | None = None,
                 wall_timeout_s: float | None = None, protocol: EmulatedProtocol | None = None) -> None:
        if not (math.isfinite(period_s) and period_s > 0):
            raise ParameterError("period_s", f"must be > 0, got {period_s}")
        if not (math.isfinite(command_timeout_s) and command_timeout_s > 0):
            raise ParameterError("command_timeout_s", f"must be > 0, got {command_timeout_s}")
        if len(rated_torque) != len(module_ids):
            raise ParameterError("rated_torque", f"needs {len(module_ids)} values, got {len(rated_torque)}")
        self.plant = plant
        self.protocol = protocol or MrmEmulated(list(module_ids), force_id)
        self.codec = self.protocol
        self.force_codec = ModuleCodec([], force_id, accept=())
        timeout_cycles = max(stale_cycles + 1, math.ceil(command_timeout_s / period_s - 1e-9))
        wall = command_timeout_s if wall_timeout_s is None else float(wall_timeout_s)
        self.modules = [EmulatedModule(int(n), float(r), wall, stale_cycles, timeout_cycles)
                        for n, r in zip(module_ids, rated_torque)]
        self._by_node = {m.node: m for m in self.modules}
        self.protocol.bind(self)
        self.force_id = force_id
        self.force_state = ModuleState.BOOT
        self.period_s = float(period_s)
        self.period_ns = int(round(period_s * 1e9))
        self.heartbeat_period_s = float(heartbeat_period_s)
        self.faults = FaultInjector(faults or FaultConfig())
        self.cycle: int | None = None
        self._stepped_cycle: int | None = None
        self._commanded: set[int] = set()
        self.stamp_ns: int | None = None
        self.stats: Counter = Counter()
        self.bus_off_until: float | None = None
        self.bus_off_events: list[tuple[float, float]] = []
        self._pending: list[tuple[float, int, can.Message]] = []
        self._seq = 0
        self._last_hb_s: float | None = None
        self._last_cyclic: dict[int, can.Message] = {}
        self._event_mark = [0] * len(self.modules)
        self._cyclic_ids = set(self.protocol.cyclic_ids())
        if force_id is not None:
            self._cyclic_ids.add(self.force_codec.frame_id("force", force_id))
        self._silent_heartbeat: set[int] = set()
        """Nodes whose heartbeat the fault injection has stopped."""

    # ------------------------------------------------------------------ state
    @property
    def truth(self) -> Any:
        """The plant's ground truth (``z_hd`` for ``human/intention_true``)."""
        return self.plant.truth

    @property
    def applied_torque(self) -> np.ndarray:
        """Torque each module applies now [N·m] (0 unless ENABLED)."""
        return np.array([m.torque if m.state == ModuleState.ENABLED else 0.0 for m in self.modules])

    @property
    def states(self) -> list[ModuleState]:
        return [m.state for m in self.modules]

    def is_bus_off(self, now_s: float) -> bool:
        """True while the injected bus-off lasts."""
        return self.bus_off_until is not None and now_s < self.bus_off_until

    @property
    def timeouts(self) -> list[tuple[int, float, float]]:
        """(node, last valid command [s], torque off [s]) for every module-side watchdog trip."""
        return sorted(((m.node, a, b) for m in self.modules for a, b in m.timeouts), key=lambda t: t[2])

    @property
    def events(self) -> list[ModuleEvent]:
        return sorted((e for m in self.modules for e in m.events), key=lambda e: e.time_s)

    # ------------------------------------------------------------------ frames in
    def receive(self, msg: can.Message, now_s: float) -> list[can.Message]:
        """A frame on the bus reached the modules; returns the frames they send now."""
        if self.is_bus_off(now_s):
            self.stats["ignored_bus_off"] += 1
            return []
        for m in self.modules:  # the firmware timers run before any frame is handled
            m.check_timeout(now_s)
        if self.faults.drop_incoming():
            return self._emit(self._event_frames(now_s), now_s)
        dec = self.protocol.decode(msg, now_s)
        if dec is None:
            return self._emit(self.protocol.replies() + self._event_frames(now_s), now_s)
        if dec.kind == "command":
            mod = self._by_node[dec.node]
            if self.cycle is None or not self.protocol.accepts_commands(dec.node):
                mod.rejected_commands += 1
            else:
                mod.on_command(dec.values, self.cycle, now_s)
                if int(dec.values["CycleEcho"]) == self.cycle % CYCLE_ECHO_MODULO:
                    self._commanded.add(dec.node)
                if len(self._commanded) == len(self.modules) and self._stepped_cycle != self.cycle:
                    self._step_plant()
            return self._emit(self._event_frames(now_s), now_s)
        return self._on_sync(int(dec.values["SyncCounter"]), now_s)

    def _on_sync(self, raw: int, now_s: float) -> list[can.Message]:
        if self.cycle is None:
            k, steps = raw, 0
        else:
            gap = (raw - self.cycle) % self.protocol.sync_modulo
            if gap == 0:
                self.stats["repeated_sync"] += 1
                return []
            k, steps = self.cycle + gap, gap
            if steps > MAX_CATCH_UP_CYCLES:
                self.stats["time_base_restarts"] += 1
                steps = 0
        self.stats["lost_sync"] += max(0, steps - 1)
        prev = self.cycle
        if steps and self._stepped_cycle == prev:
            steps -= 1  # the period after the previous SYNC was stepped when its last command arrived
        for _ in range(steps):
            self.plant.step(self.applied_torque)
        self.cycle = k
        self._commanded = set()
        self.stamp_ns = k * self.period_ns
        cfg = self.faults.config
        for node, at in cfg.reset_at_cycle.items():
            if node in self._by_node and (prev is None or prev < at) and at <= k:
                self._by_node[node].reboot(now_s, k)
                self.protocol.reboot(node, now_s)
        for node, at in cfg.fault_at_cycle.items():
            if node in self._by_node and (prev is None or prev < at) and at <= k:
                self._by_node[node].fault(now_s, ErrorCode(cfg.fault_code))
        for node, at in cfg.heartbeat_loss_at_cycle.items():
            if node in self._by_node and (prev is None or prev < at) and at <= k:
                self._silent_heartbeat.add(node)
        off_at = cfg.bus_off_at_cycle
        if off_at is not None and (prev is None or prev < off_at) and off_at <= k:
            return self._enter_bus_off(now_s)
        for m in self.modules:
            m.on_sync(k, now_s)
        if self.force_state == ModuleState.BOOT:
            self.force_state = ModuleState.READY
        js, wr = self.plant.measure(self.stamp_ns)
        out = self._event_frames(now_s)
        counter = k % COUNTER_MODULO
        applied = self.applied_torque
        for i, m in enumerate(self.modules):
            q = cs.quantise(float(js.position[i]), cs.POSITION)
            dq = cs.quantise(float(js.velocity[i]), cs.VELOCITY)
            tau = cs.quantise(float(js.effort[i]), cs.JOINT_TORQUE)
            if not all(math.isfinite(v) for v in (q, dq, tau)):
                if m.state != ModuleState.FAULT:
                    m.fault(now_s, ErrorCode.ENCODER if not math.isfinite(q) else ErrorCode.TORQUE_SENSOR)
                q, dq, tau = (v if math.isfinite(v) else 0.0 for v in (q, dq, tau))
            out += self.protocol.feedback(m.node, q, dq, tau, float(applied[i]), m.state, k, now_s)
        if self.force_id is not None:
            f = [cs.quantise(float(v), cs.FORCE) for v in np.asarray(wr.force, dtype=float)[:3]]
            f = [v if math.isfinite(v) else 0.0 for v in f]
            out.append(self.force_codec.encode("force", self.force_id, {
                "ForceX": f[0], "ForceY": f[1], "ForceZ": f[2], "State": int(self.force_state),
                "Counter": counter}, now_s))
        out += self._event_frames(now_s)
        junk = self.faults.unknown_frame(now_s)
        if junk is not None:
            out.append(junk)
        return self._emit(out, now_s, cyclic=True)

    def _enter_bus_off(self, now_s: float) -> list[can.Message]:
        self.bus_off_until = now_s + self.faults.config.bus_off_s
        self.bus_off_events.append((now_s, self.bus_off_until))
        self.stats["bus_off"] += 1
        for m in self.modules:
            m.bus_lost(now_s)
        return [can.Message(is_error_frame=True, arbitration_id=0x40, dlc=8, data=bytes(8), timestamp=now_s)]  # CAN_ERR_BUSOFF

    def _step_plant(self) -> None:
        """Every module has its command for this cycle: advance [t_k, t_k+T) now, so SYNC k+1 is answered at once."""
        self.plant.step(self.applied_torque)
        self._stepped_cycle = self.cycle
        self.stats["early_steps"] += 1

    # ------------------------------------------------------------------ frames out
    def poll(self, now_s: float) -> list[can.Message]:
        """Timers: command timeouts, heartbeats, delayed frames due by ``now_s``."""
        if self.is_bus_off(now_s):
            return []
        out: list[can.Message] = []
        for m in self.modules:
            m.check_timeout(now_s)
        out += self._event_frames(now_s)
        if self._last_hb_s is None or now_s - self._last_hb_s >= self.heartbeat_period_s:
            self._last_hb_s = now_s
            out += [self._heartbeat(m.node, m.state, now_s) for m in self.modules if m.node not in self._silent_heartbeat]
            if self.force_id is not None:
                c = self.stats["force_heartbeats"]
                self.stats["force_heartbeats"] += 1
                out.append(self.force_codec.encode("heartbeat", self.force_id, {
                    "State": int(self.force_state), "Counter": c % COUNTER_MODULO}, now_s))
        sent = self._emit(out, now_s)
        while self._pending and self._pending[0][0] <= now_s:
            sent.append(heapq.heappop(self._pending)[2])
        return sent

    def next_due(self) -> float | None:
        """Time [s] the next delayed frame is due, if any."""
        return self._pending[0][0] if self._pending else None

    def _heartbeat(self, node: int, state: ModuleState, now_s: float) -> can.Message:
        return self.protocol.heartbeat(node, state, now_s)

    def _event_frames(self, now_s: float) -> list[can.Message]:
        """Heartbeat on each state change, an error report for each event with a code."""
        out = []
        for i, m in enumerate(self.modules):
            for ev in m.events[self._event_mark[i]:]:
                if ev.code != ErrorCode.NONE or ev.what == "fault_reset":
                    out += self.protocol.error(m.node, ev.code, ev.state, now_s)
                if m.node not in self._silent_heartbeat:
                    out.append(self._heartbeat(m.node, ev.state, now_s))
            self._event_mark[i] = len(m.events)
        return out

    def _emit(self, frames: list[can.Message], now_s: float, cyclic: bool = False) -> list[can.Message]:
        """Apply drop / corruption / delay; return what goes on the bus now."""
        now_out = []
        delay = self.faults.config.delay_s
        # frames queued together leave in CAN arbitration order (lowest id first)
        for msg in sorted(frames, key=lambda m: (m.is_error_frame is False, m.arbitration_id)):
            if msg.is_error_frame:
                now_out.append(msg)
                continue
            if self.faults.drop_outgoing():
                continue
            if cyclic and msg.arbitration_id in self._cyclic_ids:
                prev = self._last_cyclic.get(msg.arbitration_id)
                self._last_cyclic[msg.arbitration_id] = msg
                msg = self.faults.maybe_corrupt(msg, prev, self.protocol.corrupt_state)
            self.stats["tx"] += 1
            if delay > 0:
                msg.timestamp = now_s + delay
                self._seq += 1
                heapq.heappush(self._pending, (now_s + delay, self._seq, msg))
            else:
                now_out.append(msg)
        return now_out
