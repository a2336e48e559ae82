"""The modules' end of the ``mrm`` protocol (``config/can/mrm_modules.dbc``): the emulator's frames."""

from __future__ import annotations

import can

from mrm_hw_bridge.protocol.backend import EmulatedProtocol
from mrm_hw_bridge.protocol.codec import Decoded, ModuleCodec
from mrm_hw_bridge.protocol.dbc import COUNTER_MODULO, SYNC_MODULO, ErrorCode, ModuleState


class MrmEmulated(EmulatedProtocol):
    """mrm module firmware frames: feedback, heartbeat and error report with 4-bit rolling counters."""

    name = "mrm"
    sync_modulo = SYNC_MODULO

    def __init__(self, module_ids: list[int], force_id: int | None) -> None:
        self.codec = ModuleCodec(list(module_ids), force_id, accept=("sync", "command"))
        self.stats = self.codec.stats
        self.module_ids = list(module_ids)
        self.force_id = force_id
        self._hb_counter: dict[int, int] = {}
        self._err_counter: dict[int, int] = {}

    def decode(self, msg: can.Message, now_s: float) -> Decoded | None:
        return self.codec.decode(msg)

    def feedback(self, node, position, velocity, torque, applied, state, cycle, timestamp) -> list[can.Message]:
        return [self.codec.encode("feedback", node, {
            "Position": position, "Velocity": velocity, "JointTorque": torque, "State": int(state),
            "Counter": cycle % COUNTER_MODULO}, timestamp)]

    def heartbeat(self, node: int, state: ModuleState, timestamp: float) -> can.Message:
        c = self._hb_counter.get(node, -1) + 1
        self._hb_counter[node] = c
        return self.codec.encode("heartbeat", node, {"State": int(state), "Counter": c % COUNTER_MODULO}, timestamp)

    def error(self, node: int, code: ErrorCode, state: ModuleState, timestamp: float) -> list[can.Message]:
        c = self._err_counter.get(node, -1) + 1
        self._err_counter[node] = c
        return [self.codec.encode("error", node, {"ErrorCode": int(code), "State": int(state),
                                                   "Counter": c % COUNTER_MODULO, "ErrorData": 0}, timestamp)]

    def cyclic_ids(self) -> set[int]:
        return {self.codec.frame_id("feedback", n) for n in self.module_ids}

    def reboot(self, node: int, timestamp: float) -> None:
        self.codec.reset_stream("command", node)  # the rebooted firmware forgot the counter
