"""The bridge's end of CiA 402: NMT, SDO configuration from the EDS, SYNC, RPDO/TPDOs, heartbeat consumer, EMCY.

canopen does what it does well here: the object dictionary from the module's EDS, the SDO
client (expedited and segmented transfers, abort codes), NMT commands, the PDO map objects
(``save`` writes the mapping by SDO, ``read`` reads it back) and the EMCY / heartbeat
parsers. The cyclic path does not use canopen's threads (``LockstepNetwork``): the bridge
core sends SYNC and one RPDO per module from its own cycle, and every received frame is
decoded here, in bus order, on the core's thread; PDO data are packed and unpacked with
the PDO map objects canopen built (``PdoMap.data`` and ``PdoVariable.raw``).

A TPDO received after SYNC(k) answers cycle k (CANopen TPDOs carry no cycle number); the
feedback of a module is complete when both TPDOs of that cycle are in.
"""

from __future__ import annotations

import math
from functools import partial
from typing import TYPE_CHECKING, Sequence

import can
import canopen

from mrm_common.errors import ConfigError, ProtocolError
from mrm_hw_bridge.protocol.backend import BridgeProtocol, FrameIO
from mrm_hw_bridge.protocol.cia402 import objects as ob
from mrm_hw_bridge.protocol.cia402.network import LockstepNetwork
from mrm_hw_bridge.protocol.cia402.pdo_codec import PdoCodec
from mrm_hw_bridge.protocol.cia402.statemachine import (
    CW_ENABLE_OPERATION, MODE_CST, MODULE_STATE, DriveState, controlword_toward,
    state_from_statusword)
from mrm_hw_bridge.protocol.codec import CodecStats, Decoded, ModuleCodec, frame_rejection
from mrm_hw_bridge.protocol.dbc import COUNTER_MODULO, ErrorCode, Mode, ModuleState

if TYPE_CHECKING:
    from mrm_hw_bridge.protocol.bus_description import BusDescription

SDO_RETRIES = 3
BOOT_TIMEOUT_S = 30.0
"""Longest wait for a drive's first heartbeat at the start [s] (a process or a drive still booting)."""


_APPLIES_TORQUE = (DriveState.SWITCHED_ON, DriveState.OPERATION_ENABLED)
"""Drive states in which an "enable operation" frame's target torque is applied."""


class Cia402Master(BridgeProtocol):
    """CiA 402 drives in cyclic synchronous torque mode (one per joint) and the mrm handle force sensor.

    Args:
        module_ids: node ids in joint order.
        force_id: node id of the handle force sensor (mrm ``ForceSensor`` frame, 0x280 + id = its TPDO2 slot), or None.
        bus: the robot's bus description (EDS, scaling per module, τ_s object, heartbeat consumer time).
    """

    name = "cia402"

    def __init__(self, module_ids: list[int], force_id: int | None, bus: "BusDescription") -> None:
        if len(bus.scalings) != len(module_ids):
            raise ConfigError("module_ids", f"{len(module_ids)} node ids for {len(bus.scalings)} drives")
        self.bus = bus
        self.module_ids = [int(n) for n in module_ids]
        self.stats = CodecStats()
        self.force_codec: ModuleCodec | None = None
        if force_id:
            self.force_codec = ModuleCodec([], force_id, accept=("force", "heartbeat", "error"))
            self.force_codec.stats = self.stats
            self._force_ids = {self.force_codec.frame_id(k, force_id) for k in ("force", "heartbeat", "error")}
            if force_id in self.module_ids:
                raise ConfigError("force_node_id", f"node {force_id} is a drive")
        else:
            self._force_ids = set()
        self.network = LockstepNetwork(self._not_started)
        self.nodes: dict[int, canopen.RemoteNode] = {}
        self.scaling = dict(zip(self.module_ids, bus.scalings))
        for n in self.module_ids:
            node = self.network.add_node(n, str(bus.eds))
            node.sdo.MAX_RETRIES = SDO_RETRIES
            self.nodes[n] = node
        self.sensor_index = ob.sensor_index(self.nodes[self.module_ids[0]].object_dictionary, bus.torque_sensor_object)
        self.maps: dict[int, dict[str, canopen.pdo.PdoMap]] = {n: self._build_maps(n) for n in self.module_ids}
        self.codecs = {n: {w: PdoCodec(p) for w, p in maps.items()} for n, maps in self.maps.items()}
        self._tpdo: dict[int, tuple[int, str]] = {}
        for n, maps in self.maps.items():
            for which in ("tpdo1", "tpdo2"):
                cob = maps[which].cob_id
                if cob is None:
                    raise ConfigError("eds", f"drive {n}: {which} has no COB-ID in the EDS")
                self._tpdo[cob] = (n, which)
        self.drive_state: dict[int, DriveState | None] = {n: None for n in self.module_ids}
        self.nmt_state: dict[int, int | None] = {n: None for n in self.module_ids}
        self._parts: dict[int, dict[str, tuple[int, dict[int, int]]]] = {n: {} for n in self.module_ids}
        self.sync_cycle = -1
        self.started = False
        self.heartbeat_at: dict[int, float | None] = {n: None for n in self.module_ids}
        self.heartbeat_lost: set[int] = set()
        self.emcy_log: list[tuple[int, int, int]] = []
        """(node, EMCY code, error register) of every emergency received."""
        for n, node in self.nodes.items():
            node.emcy.add_callback(partial(self._log_emcy, n))

    def _log_emcy(self, node: int, emcy: canopen.emcy.EmcyError) -> None:
        """canopen's EMCY callback: (node, code, register) into :attr:`emcy_log`."""
        self.emcy_log.append((node, emcy.code, emcy.register))

    # ------------------------------------------------------------------ set-up
    @staticmethod
    def _not_started(msg: can.Message) -> None:
        raise ProtocolError("cia402: start(bus) must run before any frame is sent")

    def _build_maps(self, n: int) -> dict[str, canopen.pdo.PdoMap]:
        node = self.nodes[n]
        maps = {}
        for which, (base, objs) in ob.layout(self.sensor_index).items():
            pdo = (node.rpdo if which.startswith("r") else node.tpdo)[int(which[-1])]
            pdo.clear()
            for index in objs:
                if pdo.add_variable(index) is None:
                    raise ConfigError("eds", f"{self.bus.eds.name} has no object 0x{index:04X} to map into {which}")
            pdo.cob_id = base + n
            pdo.trans_type = ob.RPDO_TRANSMISSION if which.startswith("r") else ob.TPDO_TRANSMISSION
            pdo.enabled = True
            if pdo.length > 64:
                raise ConfigError("eds", f"{which} of node {n} would be {pdo.length} bit (> 64)")
            maps[which] = pdo
        return maps

    def start(self, io: FrameIO) -> None:
        """NMT pre-operational, SDO configuration and check of every drive, then NMT operational.

        Raises:
            ConfigError: a drive that does not answer, is no CiA 402 drive, reports another rated torque
                than the description, or does not read back the PDO mapping written.
        """
        self.network._send = io.send
        self.network._recv = io.recv
        for n in self.module_ids:  # a drive is there once it sends its heartbeat (boot-up or state)
            if not self.network.pump(ob.HEARTBEAT_BASE + n, BOOT_TIMEOUT_S):
                raise ConfigError("module_ids", f"node {n}: no heartbeat within {BOOT_TIMEOUT_S:g} s (powered? "
                                  "right node id and bitrate?)")
        for n in self.module_ids:
            self.configure(n)
        for n in self.module_ids:
            self.nodes[n].nmt.state = "OPERATIONAL"
            self.nmt_state[n] = ob.NMT_OPERATIONAL
            self.switch_on(n)
        self.started = True

    def switch_on(self, n: int) -> DriveState | None:
        """Shutdown → switch on by SDO (no torque yet), so the first enabled cycle's RPDO (enable operation +
        target torque) applies its torque at once, as the mrm profile does; returns the state read back."""
        node = self.nodes[n]
        try:
            st = state_from_statusword(int(node.sdo[ob.STATUSWORD].raw))
            for _ in range(4):
                if st in (DriveState.SWITCHED_ON, DriveState.OPERATION_ENABLED):
                    break
                node.sdo[ob.CONTROLWORD].raw = controlword_toward(st, True, fault_reset=True, toggle=True)
                st = state_from_statusword(int(node.sdo[ob.STATUSWORD].raw))
        except (canopen.SdoAbortedError, canopen.SdoCommunicationError) as exc:
            raise ConfigError("can", f"node {n}: switching on by SDO failed: {exc}") from exc
        self.drive_state[n] = st
        return st

    def configure(self, n: int) -> None:
        """One drive: pre-operational, CST mode, torque limit, PDO mapping written and read back by SDO."""
        node, s = self.nodes[n], self.scaling[n]
        node.nmt.state = "PRE-OPERATIONAL"
        try:
            device = int(node.sdo[ob.DEVICE_TYPE].raw)
            if device & 0xFFFF != ob.PROFILE_402:
                raise ConfigError("eds", f"node {n}: device type 0x{device:08X} is no CiA 402 drive")
            rated = int(node.sdo[ob.RATED_TORQUE].raw)
            if abs(rated - 1000.0 * s.rated_torque_nm) > 0.5:
                raise ConfigError("can.rated_torque_nm", f"node {n}: the drive's 0x6076 is {rated} mN·m, the robot "
                                  f"description says {1000 * s.rated_torque_nm:g} mN·m")
            node.sdo[ob.MODES_OF_OPERATION].raw = MODE_CST
            node.sdo[ob.MAX_TORQUE].raw = s.max_torque_permille
            for pdo in self.maps[n].values():
                pdo.save()
            self.verify_mapping(n)
            self.codecs[n] = {w: PdoCodec(p) for w, p in self.maps[n].items()}
        except (canopen.SdoAbortedError, canopen.SdoCommunicationError) as exc:
            raise ConfigError("can", f"node {n}: SDO configuration failed: {exc}") from exc

    def read_mapping(self, n: int) -> dict[str, tuple[int, int, list[int]]]:
        """What the drive holds, read by SDO: PDO → (COB-ID, transmission type, mapped indices)."""
        node = self.nodes[n]
        out = {}
        for which in self.maps[n]:
            i = int(which[-1]) - 1
            com = 0x1400 + i if which.startswith("r") else 0x1800 + i
            mp = 0x1600 + i if which.startswith("r") else 0x1A00 + i
            cob = int(node.sdo[com][1].raw) & 0x7FF
            trans = int(node.sdo[com][2].raw)
            count = int(node.sdo[mp][0].raw)
            out[which] = (cob, trans, [int(node.sdo[mp][k].raw) >> 16 for k in range(1, count + 1)])
        return out

    def verify_mapping(self, n: int) -> None:
        """Raise ConfigError unless the drive reads back the mapping :meth:`configure` wrote."""
        got = self.read_mapping(n)
        for which, pdo in self.maps[n].items():
            want = (pdo.cob_id, pdo.trans_type, [v.index for v in pdo.map])
            if got[which] != want:
                raise ConfigError("eds", f"node {n}: {which} reads back {got[which]}, expected {want}")

    def restart(self, nodes: Sequence[int]) -> None:
        """Rebooted or silent drives: configure again and start (a reboot loses a volatile mapping)."""
        if not self.started:
            return
        for n in nodes:
            if n in self.nodes:
                self.configure(n)
                self.nodes[n].nmt.state = "OPERATIONAL"
                self.nmt_state[n] = ob.NMT_OPERATIONAL
                self.heartbeat_at[n] = None
                self.heartbeat_lost.discard(n)
                self.switch_on(n)

    # ------------------------------------------------------------------ cycle
    def sync(self, cycle: int, timestamp: float = 0.0) -> can.Message:
        self.sync_cycle = int(cycle)
        self.stats.tx["sync"] += 1
        return can.Message(arbitration_id=ob.SYNC_ID, data=bytes([cycle % ob.SYNC_OVERFLOW + 1]),
                           is_extended_id=False, timestamp=timestamp)

    def command(self, node: int, torque: float, enable: bool, mode: int, counter: int, cycle: int,
                timestamp: float = 0.0, quick_stop: bool = False) -> can.Message:
        state = self.drive_state[node]
        cw = controlword_toward(state, bool(enable) and int(mode) == Mode.TORQUE, int(mode) == Mode.FAULT_RESET,
                                quick_stop, toggle=cycle % 2 == 0)
        if not math.isfinite(float(torque)):
            raise ProtocolError(f"target torque for node {node} = {torque!r}: not finite")
        pm = self.scaling[node].permille(torque) if cw == CW_ENABLE_OPERATION else 0  # switched on / enabled
        rpdo = self.codecs[node]["rpdo1"]
        self.stats.tx["command"] += 1
        return can.Message(arbitration_id=rpdo.cob_id, data=rpdo.pack({ob.CONTROLWORD: cw, ob.TARGET_TORQUE: pm}),
                           is_extended_id=False, timestamp=timestamp)

    def applied_torque(self, node: int, msg: can.Message) -> float | None:
        """The RPDO's target torque [‰ of the rated torque → N·m] when its controlword enables operation of a
        drive last reported switched on (transition 4: it applies the torque of that same frame) or operation
        enabled, else 0."""
        values = self.codecs[node]["rpdo1"].unpack(bytes(msg.data))
        if values[ob.CONTROLWORD] != CW_ENABLE_OPERATION or self.drive_state[node] not in _APPLIES_TORQUE:
            return 0.0
        return self.scaling[node].torque(values[ob.TARGET_TORQUE])

    def stop_command(self, node: int, counter: int, cycle: int, timestamp: float = 0.0) -> can.Message:
        """Quick stop (controlword 0x0002, target torque 0): the drive's torque off at once."""
        return self.command(node, 0.0, False, Mode.OFF, counter, cycle, timestamp, quick_stop=True)

    def _reject(self, reason: str) -> None:
        self.stats.rejected[reason] += 1

    def decode(self, msg: can.Message, now_s: float | None = None) -> Decoded | None:
        now = float(msg.timestamp or 0.0) if now_s is None else float(now_s)
        unusable = frame_rejection(msg)
        if unusable is not None:
            self._reject(unusable)
            return None
        cid, data = msg.arbitration_id, bytes(msg.data)
        if self.force_codec is not None and cid in self._force_ids:
            return self.force_codec.decode(msg)
        if cid in self._tpdo:
            return self._on_tpdo(*self._tpdo[cid], data, now)
        node = cid & 0x7F
        if node in self.nodes:
            if cid - node == ob.HEARTBEAT_BASE:
                return self._on_heartbeat(node, data, now)
            if cid - node == ob.EMCY_BASE:
                return self._on_emcy(node, data, now)
            if cid - node == 0x580:
                self.network.notify(cid, bytearray(data), now)  # an SDO answer outside the start-up
                return None
        self._reject("unknown_id")
        return None

    def _on_tpdo(self, node: int, which: str, data: bytes, now: float) -> Decoded | None:
        pdo = self.codecs[node][which]
        if len(data) != pdo.length:
            self._reject("dlc")
            return None
        values = pdo.unpack(data)
        self.stats.rx[which] += 1
        if ob.STATUSWORD in values:
            st = state_from_statusword(values[ob.STATUSWORD])
            if st is None:
                self._reject("out_of_range")
                return None
            self.drive_state[node] = st
        parts = self._parts[node]
        parts[which] = (self.sync_cycle, values)
        drive = self.drive_state[node]
        state = MODULE_STATE[drive] if drive is not None else ModuleState.BOOT
        if all(parts.get(w, (None,))[0] == self.sync_cycle for w in ("tpdo1", "tpdo2")):
            v = {**parts["tpdo1"][1], **parts["tpdo2"][1]}
            parts.clear()
            s = self.scaling[node]
            self.stats.rx["feedback"] += 1
            return Decoded("feedback", node, {
                "Position": s.position(v[ob.POSITION_ACTUAL]), "Velocity": s.velocity(v[ob.VELOCITY_ACTUAL]),
                "JointTorque": s.sensor(v[self.sensor_index]), "TorqueActual": s.torque(v[ob.TORQUE_ACTUAL]),
                "State": int(state), "Counter": self.sync_cycle % COUNTER_MODULO}, now)
        return Decoded("state", node, {"State": int(state)}, now)

    def _on_heartbeat(self, node: int, data: bytes, now: float) -> Decoded | None:
        if len(data) != 1 or data[0] & 0x7F not in (ob.NMT_BOOTUP, ob.NMT_STOPPED, ob.NMT_OPERATIONAL,
                                                     ob.NMT_PRE_OPERATIONAL):
            self._reject("dlc" if len(data) != 1 else "out_of_range")
            return None
        self.network.notify(ob.HEARTBEAT_BASE + node, bytearray(data), now)
        nmt = data[0] & 0x7F
        self.nmt_state[node] = nmt
        self.heartbeat_at[node] = now
        self.stats.rx["heartbeat"] += 1
        if nmt == ob.NMT_BOOTUP:
            self.drive_state[node] = None
            return Decoded("heartbeat", node, {"State": int(ModuleState.BOOT)}, now)
        st = self.drive_state[node]
        state = MODULE_STATE[st] if st is not None else ModuleState.READY
        if nmt != ob.NMT_OPERATIONAL and state == ModuleState.ENABLED:
            state = ModuleState.READY  # a drive that left operational exchanges no PDOs: no torque
        return Decoded("heartbeat", node, {"State": int(state)}, now)

    def _on_emcy(self, node: int, data: bytes, now: float) -> Decoded | None:
        if len(data) != 8:
            self._reject("dlc")
            return None
        self.network.notify(ob.EMCY_BASE + node, bytearray(data), now)
        code, register = data[0] | data[1] << 8, data[2]
        self.stats.rx["emcy"] += 1
        st = self.drive_state[node]
        if code & 0xFF00 == 0:  # error reset / no error
            state = MODULE_STATE[st] if st is not None else ModuleState.READY
            return Decoded("error", node, {"ErrorCode": int(ErrorCode.NONE), "State": int(state)}, now)
        return Decoded("error", node, {"ErrorCode": int(ob.error_from_emcy(code)), "State": int(ModuleState.FAULT),
                                       "EmcyCode": code, "ErrorRegister": register, "SafeStop": 1}, now)

    # ------------------------------------------------------------------ watchdog, diagnostics
    def watch(self, now_s: float) -> list[tuple[int, str]]:
        """Heartbeat consumer: a drive silent for ``heartbeat_timeout_s`` → (node, ``heartbeat``), once per loss."""
        out: list[tuple[int, str]] = []
        if not self.started:
            return out
        for n in self.module_ids:
            last = self.heartbeat_at[n]
            if last is None:
                self.heartbeat_at[n] = now_s  # the consumer starts at the first cycle
                continue
            if n not in self.heartbeat_lost and now_s - last > self.bus.heartbeat_timeout_s:
                self.heartbeat_lost.add(n)
                out.append((n, "heartbeat"))
        return out

    def describe(self) -> dict[str, str]:
        nmt = {ob.NMT_BOOTUP: "BOOTUP", ob.NMT_STOPPED: "STOPPED", ob.NMT_OPERATIONAL: "OPERATIONAL",
               ob.NMT_PRE_OPERATIONAL: "PRE-OPERATIONAL", None: "UNKNOWN"}
        out = {f"drive_{n}": f"{_state_name(self.drive_state[n])} nmt {nmt.get(self.nmt_state[n], '?')}"
               for n in self.module_ids}
        out["heartbeat_lost"] = ",".join(str(n) for n in sorted(self.heartbeat_lost))
        out["emcy_frames"] = str(len(self.emcy_log))
        if self.emcy_log:
            n, code, reg = self.emcy_log[-1]
            out["emcy_last"] = f"node {n} code 0x{code:04X} register 0x{reg:02X}"
        return out


def _state_name(state: DriveState | None) -> str:
    return state.name if state is not None else "UNKNOWN"
