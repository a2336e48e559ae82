"""The modules' end of CiA 402: each module is a canopen ``LocalNode`` with the EDS, driven by the emulator.

The object dictionary, the SDO server (the bridge writes the PDO mapping, reads it back, reads
0x6076 …) and the NMT slave are canopen's (``LocalNode`` on a :class:`LockstepNetwork`, whose
answers the emulator sends). The drive side of the cycle is here: the CiA 402 state machine
(:mod:`.statemachine`) turns each RPDO's controlword into the emulated firmware's command
(operation enabled → torque, else off; a fault reset edge clears FAULT), and every SYNC is
answered with the TPDOs as the drive's *current* mapping in its object dictionary says
(``LocalNode.tpdo.read()`` at the NMT start). A reboot clears the object dictionary (volatile
mapping), sends the boot-up heartbeat and waits pre-operational for the bridge.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import can
import canopen

from mrm_hw_bridge.protocol.backend import EmulatedProtocol
from mrm_hw_bridge.protocol.cia402 import objects as ob
from mrm_hw_bridge.protocol.cia402.network import LockstepNetwork
from mrm_hw_bridge.protocol.cia402.pdo_codec import PdoCodec
from mrm_hw_bridge.protocol.cia402.statemachine import (
    MODE_CST, DriveState, next_state, statusword)
from mrm_hw_bridge.protocol.codec import CodecStats, Decoded, frame_rejection
from mrm_hw_bridge.protocol.dbc import CYCLE_ECHO_MODULO, ErrorCode, Mode, ModuleState

if TYPE_CHECKING:
    from mrm_hw_bridge.protocol.bus_description import BusDescription

_NMT_BYTE = {"INITIALISING": ob.NMT_BOOTUP, "STOPPED": ob.NMT_STOPPED, "OPERATIONAL": ob.NMT_OPERATIONAL,
             "PRE-OPERATIONAL": ob.NMT_PRE_OPERATIONAL}


class Cia402Emulated(EmulatedProtocol):
    """Emulated CiA 402 drives (see module docstring).

    Args:
        module_ids: node ids in joint order.
        force_id: the handle force sensor's node id (its frames are the emulator's, mrm format).
        bus: the robot's bus description (EDS, scaling per module, τ_s object).
    """

    name = "cia402"
    sync_modulo = ob.SYNC_OVERFLOW

    def __init__(self, module_ids: list[int], force_id: int | None, bus: "BusDescription") -> None:
        self.bus = bus
        self.module_ids = [int(n) for n in module_ids]
        self.scaling = dict(zip(self.module_ids, bus.scalings))
        self.stats = CodecStats()
        self._outbox: list[can.Message] = []
        self.network = LockstepNetwork(self._outbox.append)
        self.nodes: dict[int, canopen.LocalNode] = {}
        self._live: dict[int, dict[int, int]] = {n: {} for n in self.module_ids}
        """Current values of the process objects (statusword, position …), for PDOs and SDO reads."""
        for n in self.module_ids:
            self.nodes[n] = self._new_node(n)
        self.sensor_index = ob.sensor_index(self.nodes[self.module_ids[0]].object_dictionary, bus.torque_sensor_object)
        self.drive = {n: DriveState.SWITCH_ON_DISABLED for n in self.module_ids}
        """Self test done at power-on: switch on disabled (a reboot during the run passes not ready to switch on)."""
        self._last_cw = {n: 0 for n in self.module_ids}
        self._bootup_sent: set[int] = set()
        self._rpdo: dict[int, tuple[int, Any]] = {}
        self._tpdos: dict[int, list[Any]] = {n: [] for n in self.module_ids}
        self.firmware: Any = None
        self._last_sync: int | None = None

    def _new_node(self, n: int) -> canopen.LocalNode:
        node = canopen.LocalNode(n, canopen.import_od(str(self.bus.eds), n))
        if n in self.network:
            del self.network[n]  # a reboot: the old dictionary leaves the network
        self.network[n] = node
        rated = int(round(1000.0 * self.scaling[n].rated_torque_nm))
        node.set_data(ob.RATED_TORQUE, 0, ob.od_variable(node.object_dictionary, ob.RATED_TORQUE).encode_raw(rated))
        node.add_read_callback(lambda index, subindex, od, n=n: self._read(n, index, subindex))
        node.add_write_callback(lambda index, subindex, od, data, n=n: self._write(n, index, data))
        node.nmt.state = "PRE-OPERATIONAL"
        return node

    def _read(self, n: int, index: int, subindex: int) -> int | None:
        """SDO upload of a process object: its current value (None: the dictionary's)."""
        if subindex:
            return None
        if index == ob.STATUSWORD and self.firmware is not None:
            return statusword(self.drive_state(n))
        return self._live[n].get(index)

    def _write(self, n: int, index: int, data: bytes) -> None:
        """SDO download: a controlword by SDO runs the state machine like one in the RPDO."""
        if index == ob.CONTROLWORD and self.firmware is not None:
            self._apply_controlword(n, int.from_bytes(data[:2], "little"))
        elif index == ob.MAX_TORQUE:
            self._live[n][ob.MAX_TORQUE] = int.from_bytes(data[:2], "little")
        elif index == ob.MODES_OF_OPERATION:
            self._live[n][ob.MODES_DISPLAY] = int.from_bytes(data[:1], "little", signed=True)

    def bind(self, firmware: Any) -> None:
        """The emulator whose modules these are (its ``cycle`` and ``_by_node`` firmware states)."""
        self.firmware = firmware

    # ------------------------------------------------------------------ drive state
    def _module(self, n: int):
        return self.firmware._by_node[n]

    def drive_state(self, n: int) -> DriveState:
        """The CiA 402 state, following what the firmware did by itself (boot, fault, timeout, bus-off)."""
        m, st = self._module(n), self.drive[n]
        if m.state == ModuleState.BOOT and m.boot_cycle is not None:
            st = DriveState.NOT_READY_TO_SWITCH_ON  # rebooting during the run: ready at the next SYNC
        elif m.state == ModuleState.FAULT:
            st = DriveState.FAULT
        elif m.state == ModuleState.READY and st in (DriveState.NOT_READY_TO_SWITCH_ON, DriveState.FAULT,
                                                      DriveState.OPERATION_ENABLED):
            st = DriveState.SWITCH_ON_DISABLED  # booted, fault cleared, or dropped out (timeout, bus-off)
        self.drive[n] = st
        return st

    def accepts_commands(self, node: int) -> bool:
        return self.nodes[node].nmt.state == "OPERATIONAL"

    # ------------------------------------------------------------------ frames in
    def decode(self, msg: can.Message, now_s: float) -> Decoded | None:
        unusable = frame_rejection(msg)
        if unusable is not None:
            self.stats.rejected[unusable] += 1
            return None
        cid, data = msg.arbitration_id, bytes(msg.data)
        if cid == ob.SYNC_ID:
            if len(data) > 1:
                self.stats.rejected["dlc"] += 1
                return None
            raw = data[0] - 1 if data else ((self._last_sync or 0) + 1) % ob.SYNC_OVERFLOW
            if not 0 <= raw < ob.SYNC_OVERFLOW:
                self.stats.rejected["out_of_range"] += 1
                return None
            self._last_sync = raw
            self.stats.rx["sync"] += 1
            return Decoded("sync", 0, {"SyncCounter": raw}, now_s)
        if cid == 0x000:
            self._on_nmt(data, now_s)  # protocol-internal: nothing for the emulator core
            return None
        if cid in self._rpdo:
            return self._on_rpdo(*self._rpdo[cid], data, now_s)
        node = cid - 0x600
        if node in self.nodes:
            self.network.notify(cid, bytearray(data), now_s)  # SDO server: the answer goes to the outbox
            self.stats.rx["sdo"] += 1
            return None
        if cid & ~0x7F == ob.RPDO1_BASE and cid & 0x7F in self.nodes:
            self.stats.rejected["not_operational"] += 1  # an RPDO before the NMT start
            return None
        self.stats.rejected["unknown_id"] += 1
        return None

    def _on_nmt(self, data: bytes, now_s: float) -> None:
        if len(data) != 2:
            self.stats.rejected["dlc"] += 1
            return None
        before = {n: node.nmt.state for n, node in self.nodes.items()}
        self.network.notify(0x000, bytearray(data), now_s)
        self.stats.rx["nmt"] += 1
        for n, node in self.nodes.items():
            if node.nmt.state == "OPERATIONAL" and before[n] != "OPERATIONAL":
                self._load_pdos(n)
        return None

    def _load_pdos(self, n: int) -> None:
        """The PDO mapping the drive's object dictionary holds now (what the bridge wrote by SDO, or the EDS's)."""
        node = self.nodes[n]
        node.rpdo.read(from_od=False)
        node.tpdo.read(from_od=False)
        self._rpdo = {k: v for k, v in self._rpdo.items() if v[0] != n}
        for pdo in (node.rpdo.map or {}).values():
            if pdo.enabled and pdo.map:
                self._rpdo[pdo.cob_id] = (n, PdoCodec(pdo))
        self._tpdos[n] = [(PdoCodec(p), p.trans_type) for p in (node.tpdo.map or {}).values()
                          if p.enabled and p.map and 1 <= (p.trans_type or 0) <= 240]
        mode = ob.sdo_int(node, ob.MODES_OF_OPERATION)
        self._live[n][ob.MODES_DISPLAY] = mode

    def _on_rpdo(self, n: int, pdo: Any, data: bytes, now_s: float) -> Decoded | None:
        if not self.accepts_commands(n):
            self.stats.rejected["not_operational"] += 1
            return None
        if len(data) != pdo.length:
            self.stats.rejected["dlc"] += 1
            return None
        values = pdo.unpack(data)
        cw = values.get(ob.CONTROLWORD, self._last_cw[n])
        pm = values.get(ob.TARGET_TORQUE, 0)
        st, new = self._apply_controlword(n, cw)
        self.stats.rx["command"] += 1
        if st == DriveState.FAULT and new != DriveState.FAULT:
            enable, mode = 0, Mode.FAULT_RESET
        elif new == DriveState.OPERATION_ENABLED:
            enable, mode = 1, Mode.TORQUE
        else:
            enable, mode = 0, Mode.OFF
        s = self.scaling[n]
        lim = self._live[n].get(ob.MAX_TORQUE)
        if lim is None:
            lim = self._live[n][ob.MAX_TORQUE] = ob.sdo_int(self.nodes[n], ob.MAX_TORQUE)
        torque = s.torque(max(-lim, min(lim, pm)))
        cycle = self.firmware.cycle if self.firmware is not None and self.firmware.cycle is not None else 0
        return Decoded("command", n, {"TorqueSetpoint": torque, "Enable": enable, "Mode": int(mode),
                                      "CycleEcho": cycle % CYCLE_ECHO_MODULO, "Counter": 0}, now_s)

    def _apply_controlword(self, n: int, cw: int) -> tuple[DriveState, DriveState]:
        """(state before, state after) the controlword; operation is enabled only in CST mode (0x6060 = 10)."""
        st = self.drive_state(n)
        edge = bool(cw & 0x80) and not self._last_cw[n] & 0x80
        self._last_cw[n] = cw
        new = next_state(st, cw, edge)
        if self._live[n].get(ob.MODES_DISPLAY) != MODE_CST and new == DriveState.OPERATION_ENABLED \
                and st != DriveState.OPERATION_ENABLED:
            new = st  # only cyclic synchronous torque is emulated
        self.drive[n] = new
        return st, new

    # ------------------------------------------------------------------ frames out
    def feedback(self, node, position, velocity, torque, applied, state, cycle, timestamp) -> list[can.Message]:
        if not self.accepts_commands(node):
            return []
        s = self.scaling[node]
        live = self._live[node]
        live.update({ob.STATUSWORD: statusword(self.drive_state(node)), ob.POSITION_ACTUAL: s.position_counts(position),
                     ob.VELOCITY_ACTUAL: s.velocity_counts(velocity), self.sensor_index: s.sensor_counts(torque),
                     ob.TORQUE_ACTUAL: max(-32768, min(32767, round(applied / s.nm_per_permille)))})
        out = []
        for pdo, every in self._tpdos[node]:
            if cycle % every:
                continue
            for index in pdo.indices:
                if index not in live:  # a mapped object that is no process value: the dictionary's
                    live[index] = ob.sdo_int(self.nodes[node], index)
            out.append(can.Message(arbitration_id=pdo.cob_id, data=pdo.pack(live), is_extended_id=False,
                                   timestamp=timestamp))
        self.stats.tx["feedback"] += len(out)
        return out

    def heartbeat(self, node: int, state: ModuleState, timestamp: float) -> can.Message:
        """Boot-up (0x00) once after each (re)boot, then the NMT state."""
        if state == ModuleState.BOOT and node not in self._bootup_sent:
            self._bootup_sent.add(node)
            byte = ob.NMT_BOOTUP
        else:
            byte = _NMT_BYTE.get(self.nodes[node].nmt.state, ob.NMT_PRE_OPERATIONAL)
        self.stats.tx["heartbeat"] += 1
        return can.Message(arbitration_id=ob.HEARTBEAT_BASE + node, data=bytes([byte]), is_extended_id=False,
                           timestamp=timestamp)

    def error(self, node: int, code: ErrorCode, state: ModuleState, timestamp: float) -> list[can.Message]:
        """EMCY: the CiA code of the event (error register bit 0 = generic error), 0x0000 when cleared;
        a reset is reported by the boot-up heartbeat instead. Bytes 3-4: the mrm ErrorCode."""
        if code == ErrorCode.RESET:
            return []
        emcy = 0 if code == ErrorCode.NONE else ob.ERROR_TO_EMCY.get(code, 0x1000)
        register = 0 if code == ErrorCode.NONE else 0x01
        local = self.nodes[node]
        local.set_data(ob.ERROR_REGISTER, 0, bytes([register]))
        self.stats.tx["emcy"] += 1
        data = bytes([emcy & 0xFF, emcy >> 8, register, int(code) & 0xFF, int(code) >> 8, 0, 0, 0])
        return [can.Message(arbitration_id=ob.EMCY_BASE + node, data=data, is_extended_id=False, timestamp=timestamp)]

    def cyclic_ids(self) -> set[int]:
        return {base + n for n in self.module_ids for base in (ob.TPDO1_BASE, ob.TPDO2_BASE)}

    def corrupt_state(self, arbitration_id: int, data: bytearray) -> bytearray:
        """TPDO1: a statusword that is no CiA 402 state (0x0049); TPDO2 (no state field): one byte short."""
        if arbitration_id - ob.TPDO1_BASE in self.nodes and len(data) >= 2:
            data[0], data[1] = 0x49, 0x00
            return data
        return data[:-1]

    def reboot(self, node: int, timestamp: float) -> None:
        """Power cycle: a fresh object dictionary (EDS defaults), boot-up then pre-operational, no PDOs."""
        self._live[node] = {}
        self.nodes[node] = self._new_node(node)
        self.drive[node] = DriveState.NOT_READY_TO_SWITCH_ON
        self._last_cw[node] = 0
        self._bootup_sent.discard(node)
        self._rpdo = {k: v for k, v in self._rpdo.items() if v[0] != node}
        self._tpdos[node] = []

    def replies(self) -> list[can.Message]:
        out, self._outbox[:] = list(self._outbox), []
        return out
